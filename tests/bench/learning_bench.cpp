// The colour detectors' cost on these 2 cores: one frame through each network at the region of
// interest's input (128 px square, the shipped models), smaller and larger inputs, and a square
// 400 px input standing in for the paper's whole 400x300 frame; one training iteration.
#include <benchmark/benchmark.h>

#include <filesystem>
#include <random>

#include <opencv2/core.hpp>

#include "decant/eval/detection.h"
#include "decant/eval/pipeline.h"
#include "decant/learning/detector_net.h"
#include "decant/learning/detector_training.h"
#include "decant/learning/volume_net.h"
#include "support/fixtures.h"
#include "support/test_support.h"

namespace {

using namespace decant::learning;
namespace eval = decant::eval;

cv::Mat Noise(int size) {
  cv::Mat m(size, size, CV_8UC3);
  cv::randu(m, cv::Scalar::all(0), cv::Scalar::all(255));
  return m;
}

void BM_DetectorStep(benchmark::State& state) {
  SetThreads(2);
  DetectorConfig c;
  c.arch = static_cast<DetectorArch>(state.range(0));
  c.input_size_px = static_cast<int>(state.range(1));
  DetectorNet net(c, 1);
  const cv::Mat frame = Noise(c.input_size_px);
  for (int i = 0; i < 4; ++i)
    net.Step(frame);  // fill the multi-frame window
  for (auto _ : state)
    benchmark::DoNotOptimize(net.Step(frame));
  state.SetLabel(std::string(ToString(c.arch)) + " " + std::to_string(c.input_size_px) + " px");
}
BENCHMARK(BM_DetectorStep)
    ->Args({0, 96})
    ->Args({0, 128})
    ->Args({1, 128})
    ->Args({2, 128})
    ->Args({0, 160})
    ->Args({0, 400})
    ->Unit(benchmark::kMillisecond);

// One frame through a volume network: (arch, inputs, input px, window). The multi-frame CNN keeps
// each frame's tower output, so its frame costs one tower and the fuse, not `window` towers.
void BM_VolumeStep(benchmark::State& state) {
  SetThreads(2);
  VolumeNetConfig c;
  c.arch = static_cast<VolumeArch>(state.range(0));
  c.inputs = static_cast<VolumeInputs>(state.range(1));
  c.input_size_px = static_cast<int>(state.range(2));
  c.window = static_cast<int>(state.range(3));
  c.window_stride = c.window == 8 ? 4 : 1;
  VolumeNet net(c, 1);
  cv::Mat frame(c.input_size_px, c.input_size_px, CV_8UC(Channels(c.inputs)));
  cv::randu(frame, cv::Scalar::all(0), cv::Scalar::all(255));
  for (int i = 0; i < 40; ++i)
    net.Step(frame);  // fill the window
  for (auto _ : state)
    benchmark::DoNotOptimize(net.Step(frame));
  state.SetLabel(c.Name() + " " + std::to_string(c.input_size_px) + " px" +
                 (c.arch == VolumeArch::kMultiFrame ? ", window " + std::to_string(c.window) : ""));
}
BENCHMARK(BM_VolumeStep)
    ->Args({0, 0, 96, 8})
    ->Args({1, 0, 96, 8})
    ->Args({2, 0, 96, 8})
    ->Args({1, 1, 96, 8})
    ->Args({1, 2, 96, 8})
    ->Args({0, 0, 160, 32})
    ->Args({1, 0, 160, 32})
    ->Unit(benchmark::kMillisecond);

void BM_DetectorTrainIteration(benchmark::State& state) {
  DetectorTrainOptions o;
  o.net.arch = static_cast<DetectorArch>(state.range(0));
  o.net.input_size_px = 128;
  o.batch = 4;
  o.unroll = 8;
  o.threads = 2;
  o.pretrain_fraction = 0.0;
  o.checkpoint_every_s = 86400;
  DetectorSequence s;
  s.id = "noise";
  std::mt19937 rng(1);
  for (int i = 0; i < 40; ++i) {
    s.bgr.push_back(Noise(128));
    cv::Mat label(128, 128, CV_8UC1, cv::Scalar(0));
    label(cv::Rect(40 + i % 5, 40, 30, 30)).setTo(255);
    s.label.push_back(label);
  }
  const std::filesystem::path dir =
      std::filesystem::temp_directory_path() / "decant-bench-learning";
  for (auto _ : state) {
    state.PauseTiming();
    DetectorNet net(o.net, 1);
    o.iterations = 2;
    state.ResumeTiming();
    TrainDetector(net, {s}, o, dir, false);
  }
  std::filesystem::remove_all(dir);
  state.SetLabel(std::string(ToString(o.net.arch)) + ", 2 iterations of batch 4 x 8 frames");
}
BENCHMARK(BM_DetectorTrainIteration)
    ->Arg(0)
    ->Arg(1)
    ->Arg(2)
    ->Unit(benchmark::kMillisecond)
    ->Iterations(2);

// Loading a labelled sequence's crops for training: made from the PNGs (decode, crop, resize),
// or read from the cache beside the sequence. Counter: frames per second.
void BM_LoadDetectorFrames(benchmark::State& state) {
  const bool from_cache = state.range(0) != 0;
  static const std::filesystem::path seq = [] {
    const auto dir = std::filesystem::temp_directory_path() / "decant-bench-cache";
    std::filesystem::remove_all(dir);
    decant::testing::RecordPour(dir / "seq", "tan_mug", 350.0, 3.0, 3);
    eval::SequenceContext(dir / "seq", decant::testing::BuiltinContainer("tan_mug"))
        .WriteThermalLabels();
    return dir / "seq";
  }();
  const eval::SequenceContext context(seq, decant::testing::BuiltinContainer("tan_mug"));
  long long frames = 0;
  for (auto _ : state) {
    if (!from_cache) {
      state.PauseTiming();
      std::filesystem::remove_all(seq / "cache");
      state.ResumeTiming();
    }
    bool cached = false;
    frames +=
        static_cast<long long>(eval::LoadDetectorFrames(context, 128, {}, {}, &cached).bgr.size());
    if (cached != from_cache) state.SkipWithError("the cache was not used as asked");
  }
  state.counters["frames_per_s"] =
      benchmark::Counter(static_cast<double>(frames), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_LoadDetectorFrames)->ArgName("cached")->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
