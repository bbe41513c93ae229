// A closed-loop pour in the simulator: the engine, on the simulated rig's frames and wrist, pours
// into a simulated target; the outcome is read back from what was recorded (the simulator's scale,
// i.e. its truth), never from the estimate. For `decant-cli pour --backend sim`, `bench pours`
// and the tests.
#pragma once

#include <cstdint>
#include <filesystem>
#include <functional>
#include <optional>

#include "decant/engine/engine.h"
#include "decant/geometry/container.h"
#include "decant/sim/config.h"
#include "decant/sim/sim_backend.h"

namespace decant::sim {

struct ClosedLoopOptions {
  SimConfig config;
  std::optional<geometry::Container> target;  // required
  std::optional<geometry::Container> source;  // required
  double initial_ml = 350.0;
  double target_ml = 150.0;
  std::uint64_t seed = 0;
  engine::EngineOptions engine;
  engine::EngineParts parts;  // other stages (tests); default: those the options name
  SimBackendOptions backend;
  std::filesystem::path sequence;  // where the pour is recorded; required
  bool overwrite = false;
  // Called now and then with (seconds into the pour, the pour's time limit).
  std::function<void(double, double)> progress;

  void Validate() const;
};

struct ClosedLoopResult {
  engine::PourOutcome outcome;
  double actual_ml = 0.0;  // in the target at the end, from the recording's truth
  double spilled_ml = 0.0;
  double error_ml = 0.0;  // actual - target
  double seconds_wall = 0.0;
  double final_tilt_rad = 0.0;  // the simulated cup's, at the end (for tests)
};

// Throws InputError for invalid options; a pour that could not run (no container found) comes
// back with outcome.error set.
ClosedLoopResult RunClosedLoopPour(const ClosedLoopOptions& options);

}  // namespace decant::sim
