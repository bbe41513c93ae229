// Google Benchmark figures for the simulator: one frame of all three cameras (render only), one
// frame period of physics, and writing one frame to disk.
#include <benchmark/benchmark.h>

#include <filesystem>

#include "decant/base/resources.h"
#include "decant/dataset/sequence.h"
#include "decant/geometry/container.h"
#include "decant/sim/world.h"

namespace {

using namespace decant;

geometry::Container Builtin(const std::string& id) {
  for (auto& d : geometry::ReadContainerCatalog(FindResourceDir() / "containers")) {
    if (d.id == id) return geometry::Container(std::move(d));
  }
  throw std::runtime_error(id);
}

// A world mid-pour: tilted, the stream running, liquid in the mug.
std::unique_ptr<sim::World> MidPour() {
  auto w = std::make_unique<sim::World>(sim::SimConfig{}, Builtin("tan_mug"), Builtin("source_cup"),
                                        380.0, 1);
  while (w->truth().target_ml < 60.0 && w->frame_index() < 900)
    w->Advance(w->tilt_rad() < 1.45 ? 1.0 : 0.0);
  return w;
}

void BM_RenderFrameAllCameras(benchmark::State& state) {
  const auto w = MidPour();
  for (auto _ : state)
    benchmark::DoNotOptimize(w->Capture());
  state.counters["fps"] =
      benchmark::Counter(static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_RenderFrameAllCameras)->Unit(benchmark::kMillisecond)->MinTime(2.0);

void BM_PhysicsOneFramePeriod(benchmark::State& state) {
  auto w = MidPour();
  for (auto _ : state)
    w->Advance(0.0);
}
BENCHMARK(BM_PhysicsOneFramePeriod)->Unit(benchmark::kMillisecond);

void BM_WriteFrame(benchmark::State& state) {
  const auto w = MidPour();
  const sensors::Frame frame = w->Capture();
  const auto dir = std::filesystem::temp_directory_path() / "decant-bench-write";
  std::filesystem::remove_all(dir);
  dataset::SequenceWriter writer(dir, w->Meta(150.0));
  int index = 0;
  for (auto _ : state) {
    sensors::Frame f = frame;
    f.index = index;
    f.time_s = index / 30.0;
    ++index;
    writer.Append(f);
  }
  std::filesystem::remove_all(dir);
}
BENCHMARK(BM_WriteFrame)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
