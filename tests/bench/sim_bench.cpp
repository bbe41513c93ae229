// Google Benchmark figures for the simulator: one frame of all three cameras (render, with sensor
// noise), one frame period of physics, writing one frame to disk and reading it back (noisy or
// noise-free, at two PNG settings), and the sensor noise alone.
#include <benchmark/benchmark.h>

#include <algorithm>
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

// The frame above is rendered with the source cup standing still, so its trace is the one kept
// from the frame before. Here the cup turns a little every frame (back and forth about the pour's
// tilt) and is traced anew each time; the physics' step (BM_PhysicsOneFramePeriod) is included.
void BM_RenderFrameCupTurning(benchmark::State& state) {
  const auto w = MidPour();
  int k = 0;
  for (auto _ : state) {
    w->Advance((k++ % 2 == 0) ? 0.3 : -0.3);
    benchmark::DoNotOptimize(w->Capture());
  }
  state.counters["fps"] =
      benchmark::Counter(static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_RenderFrameCupTurning)->Unit(benchmark::kMillisecond)->MinTime(2.0);

void BM_PhysicsOneFramePeriod(benchmark::State& state) {
  auto w = MidPour();
  for (auto _ : state)
    w->Advance(0.0);
}
BENCHMARK(BM_PhysicsOneFramePeriod)->Unit(benchmark::kMillisecond);

// Writing one frame (4 PNGs): range(0) 1 stores it noisy, 0 noise-free (the noise named in
// meta.json); range(1) is the zlib level, -1 for OpenCV's fast default (SUB filter, level 1, RLE).
void BM_WriteFrame(benchmark::State& state) {
  const auto w = MidPour();
  const bool noisy = state.range(0) != 0;
  const sensors::Frame frame = noisy ? w->Capture() : w->CaptureNoiseFree();
  const auto dir = std::filesystem::temp_directory_path() / "decant-bench-write";
  std::filesystem::remove_all(dir);
  dataset::SequenceMeta meta = w->Meta(150.0);
  if (!noisy) meta.sensor_noise = w->noise().noise();
  dataset::WriterOptions options;
  options.png_compression = static_cast<int>(state.range(1));
  double bytes = 0.0;
  {
    dataset::SequenceWriter writer(dir, meta, options);
    int index = 0;
    for (auto _ : state) {
      sensors::Frame f = frame;
      f.index = index;
      f.time_s = index / 30.0;
      ++index;
      writer.Append(f);
    }
    bytes = static_cast<double>(dataset::DirectoryBytes(dir)) / std::max(1, index);
  }
  state.counters["bytes_per_frame"] = bytes;
  std::filesystem::remove_all(dir);
}
BENCHMARK(BM_WriteFrame)
    ->ArgNames({"noisy", "level"})
    ->Args({1, 1})
    ->Args({1, -1})
    ->Args({0, 1})
    ->Args({0, -1})
    ->Unit(benchmark::kMillisecond);

// Reading one frame back: decoding its PNGs, and for a noise-free one adding the noise.
void BM_ReadFrame(benchmark::State& state) {
  const auto w = MidPour();
  const bool noisy = state.range(0) != 0;
  const auto dir = std::filesystem::temp_directory_path() / "decant-bench-read";
  std::filesystem::remove_all(dir);
  dataset::SequenceMeta meta = w->Meta(150.0);
  if (!noisy) meta.sensor_noise = w->noise().noise();
  {
    dataset::SequenceWriter writer(dir, meta);
    sensors::Frame f = noisy ? w->Capture() : w->CaptureNoiseFree();
    f.index = 0;
    writer.Append(f);
  }
  const dataset::SequenceReader reader(dir);
  for (auto _ : state)
    benchmark::DoNotOptimize(reader.ReadFrame(0));
  std::filesystem::remove_all(dir);
}
BENCHMARK(BM_ReadFrame)->ArgName("noisy")->Arg(1)->Arg(0)->Unit(benchmark::kMillisecond);

void BM_ApplySensorNoise(benchmark::State& state) {
  const auto w = MidPour();
  const sensors::Frame clean = w->CaptureNoiseFree();
  for (auto _ : state) {
    sensors::Frame f = clean;
    f.rgb = clean.rgb.clone();
    f.depth_mm = clean.depth_mm.clone();
    f.thermal = clean.thermal.clone();
    w->noise().Apply(f.index, &f.rgb, &f.depth_mm, &f.thermal);
    benchmark::DoNotOptimize(f.rgb.data);
  }
}
BENCHMARK(BM_ApplySensorNoise)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
