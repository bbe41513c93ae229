#include "decant/learning/detector_training.h"

#include <link.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <random>

#include <opencv2/core.hpp>

#include "checkpoint.h"
#include "decant/base/error.h"
#include "decant/base/hash.h"
#include "detector_module.h"

namespace decant::learning {
namespace fs = std::filesystem;

namespace {

using Clock = std::chrono::steady_clock;

struct ClipRef {
  int sequence = 0;
  int start = 0;
  cv::Rect crop;  // in input pixels; the whole input outside pre-training
  bool mirror = false;
  cv::Scalar gain{1.0, 1.0, 1.0};
  cv::Scalar offset{0.0, 0.0, 0.0};
};

// A uniform draw in [lo, hi] from 24 bits of the generator (portable, unlike the standard
// library's distributions).
double UniformIn(std::mt19937_64& rng, double lo, double hi) {
  return lo + (hi - lo) * static_cast<double>(rng() >> 40) / static_cast<double>((1 << 24) - 1);
}

void DrawAugmentation(std::mt19937_64& rng, ClipRef& clip) {
  clip.mirror = (rng() & 1) != 0;
  const double shift = UniformIn(rng, -24.0, 24.0);
  for (int c = 0; c < 3; ++c) {
    clip.gain[c] = UniformIn(rng, 0.75, 1.25);
    clip.offset[c] = shift;
  }
}

class Sampler {
 public:
  Sampler(const std::vector<DetectorSequence>& data, int size) : data_(data), size_(size) {
    for (int s = 0; s < static_cast<int>(data.size()); ++s)
      for (int i = 0; i < static_cast<int>(data[s].label.size()); ++i)
        if (cv::countNonZero(data[s].label[i]) > 0) liquid_.push_back({s, i});
    for (int s = 0; s < static_cast<int>(data.size()); ++s)
      total_ += data[s].bgr.size();
  }
  bool has_liquid() const { return !liquid_.empty(); }

  ClipRef Draw(std::mt19937_64& rng, int length, bool pretraining) const {
    ClipRef r;
    if (pretraining) {
      // A crop of liquid: half the input, around a liquid pixel of a frame that has some.
      const auto [s, i] = liquid_[Uniform(rng, liquid_.size())];
      r.sequence = s;
      const int n = static_cast<int>(data_[s].bgr.size());
      r.start = std::clamp(i - length / 2, 0, std::max(0, n - length));
      std::vector<cv::Point> points;
      cv::findNonZero(data_[s].label[i], points);
      const cv::Point p = points[Uniform(rng, points.size())];
      const int half = size_ / 2;
      const int jitter = static_cast<int>(Uniform(rng, half / 2 + 1)) - half / 4;
      const int x = std::clamp(p.x - half / 2 + jitter, 0, size_ - half);
      const int y = std::clamp(p.y - half / 2 - jitter, 0, size_ - half);
      r.crop = {x, y, half, half};
      return r;
    }
    std::size_t k = Uniform(rng, total_);
    for (r.sequence = 0; k >= data_[r.sequence].bgr.size(); ++r.sequence)
      k -= data_[r.sequence].bgr.size();
    const int n = static_cast<int>(data_[r.sequence].bgr.size());
    r.start = std::clamp(static_cast<int>(k) - length / 2, 0, std::max(0, n - length));
    r.crop = {0, 0, size_, size_};
    return r;
  }

 private:
  static std::size_t Uniform(std::mt19937_64& rng, std::size_t n) {
    // Not std::uniform_int_distribution: its draws differ between standard libraries.
    return static_cast<std::size_t>(rng() % n);
  }
  const std::vector<DetectorSequence>& data_;
  int size_;
  std::size_t total_ = 0;
  std::vector<std::pair<int, int>> liquid_;
};

// A batch of clips as input [B, T, 3, h, w] and targets [B, T, h, w].
std::pair<torch::Tensor, torch::Tensor> MakeBatch(const std::vector<DetectorSequence>& data,
                                                  const std::vector<ClipRef>& clips, int length) {
  const int h = clips[0].crop.height, w = clips[0].crop.width;
  std::vector<cv::Mat> crops;
  std::vector<const cv::Mat*> images;
  torch::Tensor target =
      torch::zeros({static_cast<int64_t>(clips.size()), length, h, w}, torch::kLong);
  auto acc = target.accessor<int64_t, 4>();
  crops.reserve(clips.size() * length);
  for (std::size_t b = 0; b < clips.size(); ++b) {
    const DetectorSequence& s = data[clips[b].sequence];
    const int n = static_cast<int>(s.bgr.size());
    for (int t = 0; t < length; ++t) {
      const int i = std::min(n - 1, clips[b].start + t);
      const ClipRef& clip = clips[b];
      cv::Mat crop = s.bgr[i](clip.crop).clone();
      cv::Mat label = s.label[i](clip.crop);
      if (clip.mirror) {
        cv::flip(crop, crop, 1);
        cv::Mat mirrored;  // never in place: `label` views the training data
        cv::flip(label, mirrored, 1);
        label = mirrored;
      }
      if (clip.gain != cv::Scalar(1.0, 1.0, 1.0) || clip.offset != cv::Scalar(0.0, 0.0, 0.0)) {
        cv::Matx34d m = cv::Matx34d::zeros();
        for (int c = 0; c < 3; ++c) {
          m(c, c) = clip.gain[c];
          m(c, 3) = clip.offset[c];
        }
        cv::transform(crop, crop, m);  // saturating, in 8 bits
      }
      crops.push_back(crop);
      for (int y = 0; y < h; ++y) {
        const unsigned char* row = label.ptr(y);
        for (int x = 0; x < w; ++x)
          acc[b][t][y][x] = row[x] != 0 ? 1 : 0;
      }
    }
  }
  for (const cv::Mat& c : crops)
    images.push_back(&c);
  DECANT_DEMAND(h == w);
  torch::Tensor input =
      ToInput(images, h).reshape({static_cast<int64_t>(clips.size()), length, 3, h, w});
  return {input, target};
}

}  // namespace

DetectorTrainResult TorchBackend::TrainDetector(
    DetectorNet& net, const std::vector<DetectorSequence>& data,
    const DetectorTrainOptions& options, const fs::path& model_dir, bool resume,
    const std::function<void(const DetectorTrainProgress&)>& progress,
    const std::atomic<bool>* cancel) const {
  options.Validate();
  if (!(net.config().arch == options.net.arch &&
        net.config().input_size_px == options.net.input_size_px &&
        net.config().window == options.net.window))
    throw InputError("training options: the network's configuration differs from options.net");
  for (const DetectorSequence& s : data) {
    if (s.bgr.size() != s.label.size() || s.bgr.empty())
      throw InputError("training data '" + s.id +
                       "': frames and labels differ in number or are none");
    for (std::size_t i = 0; i < s.bgr.size(); ++i)
      if (s.bgr[i].type() != CV_8UC3 || s.bgr[i].rows != options.net.input_size_px ||
          s.bgr[i].cols != options.net.input_size_px || s.label[i].type() != CV_8UC1 ||
          s.label[i].size() != s.bgr[i].size())
        throw InputError("training data '" + s.id + "' frame " + std::to_string(i) +
                         ": expected BGR8 and 8-bit labels of " +
                         std::to_string(options.net.input_size_px) + " px square");
  }
  if (data.empty()) throw InputError("training data: no sequences");
  const Sampler sampler(data, options.net.input_size_px);
  if (!sampler.has_liquid())
    throw InputError("training data: no frame has a liquid label (label the sequences first)");

  SetThreads(options.threads);
  TorchDetectorNet& impl = TorchOf(net);
  impl.state = {};
  DetectorModule& module = impl.module;
  torch::optim::Adam optimizer(module->parameters(),
                               torch::optim::AdamOptions(options.learning_rate));
  std::mt19937_64 rng(options.seed);
  DetectorTrainResult result;

  const Checkpoint checkpoint_files(model_dir, options.ToJson(), DetectorDataHash(data));
  if (resume) checkpoint_files.Resume(*module, optimizer, rng, result);
  auto checkpoint = [&] {
    checkpoint_files.Save(*module, optimizer, rng,
                          {result.iterations, result.seconds, result.loss});
  };

  const bool recurrent = options.net.arch != DetectorArch::kCnn;
  const int length = recurrent ? options.unroll : 1;
  const int pretrain_iterations =
      static_cast<int>(std::lround(options.pretrain_fraction * options.iterations));
  const torch::Tensor class_weight =
      torch::tensor({1.0f, static_cast<float>(options.liquid_weight)});
  module->train();
  RunTraining(
      options.iterations, pretrain_iterations, options.checkpoint_every_s,
      [&](bool pretraining) {
        // The single-frame CNN sees frames, so a batch of them costs what one clip does.
        const int batch = recurrent ? options.batch : options.batch * options.unroll;
        std::vector<ClipRef> clips;
        for (int b = 0; b < batch; ++b) {
          clips.push_back(sampler.Draw(rng, length, pretraining));
          if (options.augment) DrawAugmentation(rng, clips.back());
        }
        auto [input, target] = MakeBatch(data, clips, length);
        optimizer.zero_grad();
        const torch::Tensor logits = module->ForwardClip(input);  // [B, T, 2, h, w]
        const torch::Tensor flat = logits.reshape({-1, 2, logits.size(3), logits.size(4)});
        const torch::Tensor loss = torch::nn::functional::cross_entropy(
            flat, target.reshape({-1, target.size(2), target.size(3)}),
            torch::nn::functional::CrossEntropyFuncOptions().weight(class_weight));
        loss.backward();
        optimizer.step();
        return loss.item<double>();
      },
      checkpoint, progress, cancel, result);
  module->eval();
  impl.state = {};
  return result;
}

BlasReport TorchBackend::CheckBlas() const {
  BlasReport r;
  // Make sure libblas.so.3 is loaded (libtorch loads it on the first matrix product anyway).
  torch::NoGradGuard no_grad;
  const torch::Tensor a = torch::ones({512, 12800}), b = torch::ones({12800, 256});
  (void)torch::mm(a.narrow(0, 0, 8), b.narrow(1, 0, 8));
  const auto t0 = Clock::now();
  const torch::Tensor c = torch::mm(a, b);
  r.matmul_ms = std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
  DECANT_DEMAND(c.numel() == 512 * 256);
  dl_iterate_phdr(
      [](dl_phdr_info* info, std::size_t, void* data) {
        const std::string name = info->dlpi_name ? info->dlpi_name : "";
        if (name.find("libblas") != std::string::npos ||
            name.find("libopenblas") != std::string::npos ||
            name.find("libmkl") != std::string::npos || name.find("libblis") != std::string::npos) {
          std::error_code ec;
          const fs::path real = fs::canonical(name, ec);
          auto* out = static_cast<std::string*>(data);
          if (out->empty() || name.find("libblas") != std::string::npos)
            *out = ec ? name : real.string();
        }
        return 0;
      },
      &r.library);
  r.optimised = r.library.find("openblas") != std::string::npos ||
                r.library.find("blis") != std::string::npos ||
                r.library.find("mkl") != std::string::npos;
  return r;
}

}  // namespace decant::learning
