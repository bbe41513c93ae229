// Google Benchmark figures for perception: the thermal labels of one frame mid-pour, as the engine
// and `decant-cli label` make them (the container located, the surface and the stream each
// registered for its own height). They are most of a pour's per-frame work (README, latency).
#include <benchmark/benchmark.h>

#include <opencv2/core.hpp>

#include "decant/perception/container_locator.h"
#include "decant/perception/thermal_labels.h"
#include "decant/sim/world.h"
#include "support/test_support.h"

namespace {

using namespace decant;

// The tan mug mid-pour (the stream running, liquid in the mug), its container located from the
// first frame's depth.
void BM_LabelThermalFrame(benchmark::State& state) {
  sim::World w(sim::SimConfig{}, decant::testing::BuiltinContainer("tan_mug"),
               decant::testing::BuiltinContainer("source_cup"), 380.0, 1);
  const perception::LocateResult located = perception::LocateContainer(
      w.Capture().depth_mm, w.rig().depth_camera(), w.target(), w.rig().rgb_camera());
  if (!located.ok()) {
    state.SkipWithError(located.message.c_str());
    return;
  }
  while (w.truth().target_ml < 60.0 && w.frame_index() < 900)
    w.Advance(w.tilt_rad() < 1.45 ? 1.0 : 0.0);
  const sensors::Frame f = w.Capture();
  const perception::ThermalLabeller labeller(
      w.rig().rgb_camera(), w.rig().thermal_camera(), w.Meta(0.0).thermal_scale, "",
      located.X_WR.translation().z(), w.target().cavity().rim_height_m(), located.regions);
  int labelled = 0;
  for (auto _ : state) {
    const perception::ThermalLabels labels = labeller.Label(f.thermal);
    labelled = cv::countNonZero(labels.mask);
    benchmark::DoNotOptimize(labelled);
  }
  state.counters["labelled_px"] = labelled;
}
BENCHMARK(BM_LabelThermalFrame)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
