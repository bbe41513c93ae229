#include "decant/learning/volume_training.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <random>

#include <opencv2/core.hpp>

#include "checkpoint.h"
#include "decant/base/error.h"
#include "decant/base/hash.h"
#include "volume_module.h"

namespace decant::learning {
namespace fs = std::filesystem;

namespace {

using Clock = std::chrono::steady_clock;

// Not std::uniform_int_distribution: its draws differ between standard libraries.
std::size_t Uniform(std::mt19937_64& rng, std::size_t n) {
  return static_cast<std::size_t>(rng() % n);
}
double UniformIn(std::mt19937_64& rng, double lo, double hi) {
  return lo + (hi - lo) * static_cast<double>(rng() >> 40) / static_cast<double>((1 << 24) - 1);
}

// One training sample: the frames it sees (oldest first) and the frames whose volume it is
// scored on (the last for a window, every frame for a clip or a single frame).
struct Sample {
  int sequence = 0;
  std::vector<int> frames;
  bool mirror = false;
  double gain = 1.0, offset = 0.0;  // the colour channels' jitter
};

class Sampler {
 public:
  Sampler(const std::vector<VolumeSequence>& data, const VolumeNetConfig& net, int unroll)
      : data_(data), net_(net), unroll_(unroll) {
    for (int s = 0; s < static_cast<int>(data.size()); ++s) {
      const FrameRange r = ChangingFrames(data[s].volume_ml);
      for (int i = r.first; i <= r.last; ++i)
        changing_.push_back({s, i});
      for (int i = 0; i < static_cast<int>(data[s].input.size()); ++i)
        all_.push_back({s, i});
    }
  }

  Sample Draw(std::mt19937_64& rng, bool pretraining) const {
    const auto& pool = pretraining && !changing_.empty() ? changing_ : all_;
    const auto [s, i] = pool[Uniform(rng, pool.size())];
    const int n = static_cast<int>(data_[s].input.size());
    Sample r;
    r.sequence = s;
    switch (net_.arch) {
      case VolumeArch::kCnn:
        r.frames = {i};
        break;
      case VolumeArch::kMultiFrame:
        for (int w = net_.window - 1; w >= 0; --w)
          r.frames.push_back(std::max(0, i - w * net_.window_stride));
        break;
      case VolumeArch::kLstm: {
        // A clip that holds the drawn frame, starting where it may.
        const int start =
            std::clamp(i - static_cast<int>(Uniform(rng, unroll_)), 0, std::max(0, n - unroll_));
        for (int t = 0; t < unroll_; ++t)
          r.frames.push_back(std::min(n - 1, start + t));
        break;
      }
    }
    return r;
  }

 private:
  const std::vector<VolumeSequence>& data_;
  VolumeNetConfig net_;
  int unroll_;
  std::vector<std::pair<int, int>> changing_, all_;
};

void Augment(std::mt19937_64& rng, Sample& s, bool colour) {
  s.mirror = (rng() & 1) != 0;
  if (colour) {
    s.gain = UniformIn(rng, 0.75, 1.25);
    s.offset = UniformIn(rng, -24.0, 24.0);
  }
}

// Inputs [B, T, C, S, S] and the class targets [B, T'] (T' = 1 for a window).
std::pair<torch::Tensor, torch::Tensor> MakeBatch(const std::vector<VolumeSequence>& data,
                                                  const std::vector<Sample>& samples,
                                                  const VolumeNetConfig& net) {
  const int channels = Channels(net.inputs), size = net.input_size_px;
  const auto b = static_cast<int64_t>(samples.size());
  const auto t = static_cast<int64_t>(samples[0].frames.size());
  const int64_t scored = net.arch == VolumeArch::kMultiFrame ? 1 : t;
  torch::Tensor target = torch::empty({b, scored}, torch::kLong);
  auto acc = target.accessor<int64_t, 2>();
  std::vector<cv::Mat> owned;
  owned.reserve(samples.size() * t);
  std::vector<const cv::Mat*> images;
  for (int64_t k = 0; k < b; ++k) {
    const Sample& s = samples[k];
    const VolumeSequence& seq = data[s.sequence];
    for (int64_t j = 0; j < t; ++j) {
      const cv::Mat& m = seq.input[s.frames[j]];
      if (!s.mirror && s.gain == 1.0 && s.offset == 0.0) {
        images.push_back(&m);
        continue;
      }
      cv::Mat a;
      if (s.mirror)
        cv::flip(m, a, 1);
      else
        a = m.clone();
      if (s.gain != 1.0 || s.offset != 0.0) {
        // Channels 1-3 are the colour image (VolumeInputs::kDetectionRgb); saturating.
        std::vector<cv::Mat> planes;
        cv::split(a, planes);
        for (int c = 1; c < 4; ++c)
          planes[c].convertTo(planes[c], CV_8UC1, s.gain, s.offset);
        cv::merge(planes, a);
      }
      owned.push_back(a);
      images.push_back(&owned.back());
    }
    for (int64_t j = 0; j < scored; ++j) {
      const int frame = s.frames[net.arch == VolumeArch::kMultiFrame ? t - 1 : j];
      acc[k][j] = net.ClassOf(seq.volume_ml[frame]);
    }
  }
  torch::Tensor input = ToInput(images, size, channels).reshape({b, t, channels, size, size});
  return {input, target};
}

// The softmax loss on the volume's class, or (sigma > 0) against a Gaussian over the classes
// around it.
torch::Tensor Loss(const torch::Tensor& logits, const torch::Tensor& classes, double sigma) {
  if (sigma <= 0.0) return torch::nn::functional::cross_entropy(logits, classes);
  const torch::Tensor k = torch::arange(logits.size(1), torch::kFloat).unsqueeze(0);
  const torch::Tensor d = (k - classes.to(torch::kFloat).unsqueeze(1)) / static_cast<float>(sigma);
  torch::Tensor soft = torch::exp(-0.5f * d * d);
  soft = soft / soft.sum(1, true);
  return -(soft * torch::log_softmax(logits, 1)).sum(1).mean();
}

}  // namespace

DetectorTrainResult TorchBackend::TrainVolume(
    VolumeNet& net, const std::vector<VolumeSequence>& data, const VolumeTrainOptions& options,
    const fs::path& model_dir, bool resume,
    const std::function<void(const DetectorTrainProgress&)>& progress,
    const std::atomic<bool>* cancel) const {
  options.Validate();
  if (net.config().ToJson() != options.net.ToJson())
    throw InputError("training options: the network's configuration differs from options.net");
  if (data.empty()) throw InputError("training data: no sequences");
  const int channels = Channels(options.net.inputs), size = options.net.input_size_px;
  for (const VolumeSequence& s : data) {
    if (s.input.size() != s.volume_ml.size() || s.input.empty())
      throw InputError("training data '" + s.id +
                       "': frames and volumes differ in number or are none");
    for (std::size_t i = 0; i < s.input.size(); ++i) {
      if (s.input[i].type() != CV_8UC(channels) || s.input[i].rows != size ||
          s.input[i].cols != size)
        throw InputError("training data '" + s.id + "' frame " + std::to_string(i) + ": expected " +
                         std::to_string(channels) + " 8-bit channels of " + std::to_string(size) +
                         " px square");
      if (!std::isfinite(s.volume_ml[i]))
        throw InputError("training data '" + s.id + "' frame " + std::to_string(i) +
                         ": the reference volume is not a number");
    }
  }

  SetThreads(options.threads);
  TorchVolumeNet& impl = TorchOf(net);
  impl.state = {};
  VolumeModule& module = impl.module;
  torch::optim::Adam optimizer(module->parameters(),
                               torch::optim::AdamOptions(options.learning_rate));
  std::mt19937_64 rng(options.seed);
  DetectorTrainResult result;
  const Checkpoint checkpoint_files(model_dir, options.ToJson(), VolumeDataHash(data));
  if (resume) checkpoint_files.Resume(*module, optimizer, rng, result);
  auto checkpoint = [&] {
    checkpoint_files.Save(*module, optimizer, rng,
                          {result.iterations, result.seconds, result.loss});
  };

  const Sampler sampler(data, options.net, options.unroll);
  const bool colour = options.net.inputs == VolumeInputs::kDetectionRgb;
  const int pretrain_iterations =
      static_cast<int>(std::lround(options.pretrain_fraction * options.iterations));
  const int batch = options.EffectiveBatch();
  module->train();
  RunTraining(
      options.iterations, pretrain_iterations, options.checkpoint_every_s,
      [&](bool pretraining) {
        // Dropout draws from torch's generator: seeded per iteration, so a resumed run drops
        // the same units as an uninterrupted one.
        torch::manual_seed(options.seed * 1000003ull +
                           static_cast<std::uint64_t>(result.iterations));
        std::vector<Sample> samples;
        for (int b = 0; b < batch; ++b) {
          samples.push_back(sampler.Draw(rng, pretraining));
          if (options.augment) Augment(rng, samples.back(), colour);
        }
        auto [input, target] = MakeBatch(data, samples, options.net);
        optimizer.zero_grad();
        const torch::Tensor logits = module->ForwardClip(input);  // [B, T', classes]
        const torch::Tensor loss = Loss(logits.reshape({-1, options.net.classes}),
                                        target.reshape({-1}), options.label_sigma_classes);
        loss.backward();
        optimizer.step();
        return loss.item<double>();
      },
      checkpoint, progress, cancel, result);
  module->eval();
  impl.state = {};
  return result;
}

VolumeRun TorchBackend::RunVolumeNet(VolumeNet& net, const std::vector<VolumeSequence>& data,
                                     const std::function<void(int, int)>& progress) const {
  const VolumeNetConfig& c = net.config();
  VolumeRun run;
  run.confusion.assign(c.classes, std::vector<double>(c.classes, 0.0));
  double sq = 0.0;
  long long frames = 0;
  const auto t0 = Clock::now();
  int total = 0, done = 0;
  for (const VolumeSequence& s : data)
    total += static_cast<int>(s.input.size());
  for (const VolumeSequence& s : data) {
    net.Reset();
    std::vector<double>& expected = run.expected_ml.emplace_back();
    for (std::size_t i = 0; i < s.input.size(); ++i) {
      const std::vector<double> p = net.Step(s.input[i]);
      double e = 0.0;
      for (int k = 0; k < c.classes; ++k)
        e += p[k] * c.ClassCentre(k);
      expected.push_back(e);
      if (std::isfinite(e)) {
        const int j = c.ClassOf(s.volume_ml[i]);
        for (int k = 0; k < c.classes; ++k)
          run.confusion[k][j] += p[k];
        sq += (e - s.volume_ml[i]) * (e - s.volume_ml[i]);
        ++frames;
      }
      if (progress) progress(++done, total);
    }
  }
  net.Reset();
  run.rmse_ml = frames > 0 ? std::sqrt(sq / frames) : 0.0;
  run.ms_per_frame =
      total > 0 ? std::chrono::duration<double, std::milli>(Clock::now() - t0).count() / total
                : 0.0;
  return run;
}

}  // namespace decant::learning
