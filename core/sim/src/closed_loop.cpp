#include "decant/sim/closed_loop.h"

#include <chrono>
#include <memory>

#include "decant/base/error.h"
#include "decant/sim/world.h"

namespace decant::sim {

void ClosedLoopOptions::Validate() const {
  config.Validate();
  engine.Validate();
  if (!target || !source) throw InputError("pour: a target and a source container are required");
  if (!(initial_ml > 0.0 && initial_ml <= source->cavity().capacity_ml())) {
    throw InputError("--initial-ml " + std::to_string(initial_ml) +
                     ": expected 0 < initial <= " + std::to_string(source->cavity().capacity_ml()) +
                     " ml (the source cup's capacity)");
  }
  if (!(target_ml > 0.0 && target_ml < initial_ml)) {
    throw InputError("--target-ml " + std::to_string(target_ml) +
                     ": expected 0 < target < the initial volume (" + std::to_string(initial_ml) +
                     " ml)");
  }
  if (sequence.empty()) throw InputError("pour: a sequence directory to record into is required");
}

ClosedLoopResult RunClosedLoopPour(const ClosedLoopOptions& o) {
  o.Validate();
  const auto start = std::chrono::steady_clock::now();
  auto world = std::make_unique<World>(o.config, *o.target, *o.source, o.initial_ml, o.seed);
  const double limit_s = o.engine.control.max_duration_s;
  SimBackend backend(std::move(world), o.backend);
  engine::Engine engine(backend.frames(), backend.robot(), o.engine, o.parts);
  auto request = std::make_shared<engine::PourRequest>();
  request->container = std::make_shared<const geometry::Container>(*o.target);
  request->target_ml = o.target_ml;
  request->initial_ml = o.initial_ml;
  request->source_container_id = o.source->definition().id;
  request->sequence = o.sequence;
  request->overwrite = o.overwrite;
  request->seed = o.seed;
  engine.Post({engine::Command::Type::kStartPour, request, 0.0});
  engine.Start();
  std::optional<engine::PourOutcome> outcome;
  // The simulation runs as fast as it can; allow far more wall time than any pour needs.
  const double wall_limit_s = 60.0 + 20.0 * (limit_s + o.engine.settle_s + 5.0);
  for (;;) {
    outcome = engine.WaitForPours(1, 0.5);
    if (outcome) break;
    if (o.progress) o.progress(std::min(backend.world().time_s(), limit_s), limit_s);
    if (std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count() >
        wall_limit_s) {
      engine.Post({engine::Command::Type::kEmergencyStop, nullptr, 0.0});
      outcome = engine.WaitForPours(1, 10.0);
      break;
    }
  }
  engine.Stop();
  DECANT_DEMAND(outcome.has_value());
  ClosedLoopResult r;
  r.outcome = *outcome;
  r.actual_ml = outcome->recorded_target_ml.value_or(0.0);
  r.spilled_ml = outcome->recorded_spilled_ml.value_or(0.0);
  r.error_ml = r.actual_ml - o.target_ml;
  r.final_tilt_rad = backend.world().tilt_rad();
  r.seconds_wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return r;
}

}  // namespace decant::sim
