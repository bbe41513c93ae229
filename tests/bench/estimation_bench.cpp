// The model-based observation's per-frame cost: the likelihood of a 640x480 label image over
// every bin, with the expected masks precomputed for the pose. The issue asks for at most 2 ms.
#include <benchmark/benchmark.h>

#include "decant/base/resources.h"
#include "decant/estimation/model_based.h"
#include "decant/sim/world.h"

namespace {

using namespace decant;

geometry::Container Builtin(const std::string& id) {
  for (auto& d : geometry::ReadContainerCatalog(FindResourceDir() / "containers")) {
    if (d.id == id) return geometry::Container(std::move(d));
  }
  throw std::runtime_error(id);
}

void BM_ModelBasedLikelihood(benchmark::State& state) {
  sim::World w(sim::SimConfig{}, Builtin("small_bowl"), Builtin("source_cup"), 380.0, 1);
  while (w.truth().target_ml < 150.0 && w.frame_index() < 900)
    w.Advance(w.tilt_rad() < 1.45 ? 1.0 : 0.0);
  const sensors::Frame f = w.Capture();
  const estimation::VolumeBins bins{0.0, 400.0, static_cast<int>(state.range(0))};
  const estimation::ModelBasedObserver observer(w.target(), w.rig().X_WR(), w.rig().rgb_camera(),
                                                bins);
  for (auto _ : state)
    benchmark::DoNotOptimize(observer.LogLikelihood(f.truth_mask));
  state.counters["inner_pixels"] = observer.inner_pixels();
}
BENCHMARK(BM_ModelBasedLikelihood)->Arg(20)->Arg(100)->Unit(benchmark::kMicrosecond);

void BM_ModelBasedPrecompute(benchmark::State& state) {
  sim::World w(sim::SimConfig{}, Builtin("tan_mug"), Builtin("source_cup"), 380.0, 1);
  const estimation::VolumeBins bins;
  for (auto _ : state) {
    benchmark::DoNotOptimize(
        estimation::ModelBasedObserver(w.target(), w.rig().X_WR(), w.rig().rgb_camera(), bins));
  }
}
BENCHMARK(BM_ModelBasedPrecompute)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
