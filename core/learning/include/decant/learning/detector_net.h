// The paper's colour liquid detectors (Schenck & Fox 2017, section IV-A and Figure 2; their
// 2016 work for the baselines), on libtorch behind a pimpl: no torch header is reachable from
// here.
//
// Every architecture shares one tower: convolutions of 32 5x5 kernels x4 and 32 17x17, ReLU
// after each, 2x2 max pooling with stride 2 after the first three (1/8 of the input's size).
//   kLstm        the LSTM-CNN: the recurrent state (20 channels) through 3 convolutions of
//                20 5x5 kernels, and the tower's output, into a convolutional LSTM with 20 1x1
//                kernels per gate; the recurrent and cell states carry from frame to frame.
//   kCnn         the single-frame CNN: the tower alone.
//   kMultiFrame  the multi-frame CNN: the tower over a window of frames, concatenated
//                channel-wise, one more convolution of 32 5x5 kernels. Each frame's tower output
//                is kept, so a new frame runs the tower once.
// then a 1x1 convolution of 64, a 16x16 deconvolution (stride 8) back to the input's size and a
// softmax over not-liquid / liquid per pixel.
//
// Input: an 8-bit BGR image (OpenCV's order), resized to the configured input size and
// normalised as (v / 255 - 0.5) / 0.25. Output: P(liquid) per pixel, CV_32FC1 at the input's size.
#pragma once

#include <cstdint>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>
#include <opencv2/core/mat.hpp>

namespace decant::learning {

// The model directory's format; a directory of another version is refused by name.
inline constexpr int kModelFormatVersion = 1;

enum class DetectorArch { kLstm, kCnn, kMultiFrame };
const char* ToString(DetectorArch arch);  // "lstm", "cnn", "mf"
// Throws InputError naming the spelling and the choices.
DetectorArch DetectorArchFromString(const std::string& name);

struct DetectorConfig {
  DetectorArch arch = DetectorArch::kLstm;
  int input_size_px = 128;  // square input side, a multiple of 8 in [32, 512]
  int window = 4;           // kMultiFrame: frames per window, [2, 32]

  void Validate() const;  // throws InputError naming the field
  nlohmann::json ToJson() const;
  static DetectorConfig FromJson(const nlohmann::json& j, const std::string& where);
};

// Threads libtorch's CPU operators use; 0 = the machine's cores. Call before the first network.
// Loads nothing: before libtorch's plugin is loaded (backend.h) the count is kept for it.
void SetThreads(int threads);

class DetectorNet {
 public:
  // A freshly initialised network (weights from `seed`).
  DetectorNet(const DetectorConfig& config, std::uint64_t seed);
  ~DetectorNet();
  DetectorNet(DetectorNet&&) noexcept;
  DetectorNet& operator=(DetectorNet&&) noexcept;
  DetectorNet(const DetectorNet&) = delete;
  DetectorNet& operator=(const DetectorNet&) = delete;

  // A model directory (model.json + weights.pt). Throws InputError naming the file when it is
  // missing, of another format version, another architecture than `expected` (when given), or
  // its weights do not fit the architecture.
  static DetectorNet Load(const std::filesystem::path& model_dir);
  static DetectorNet Load(const std::filesystem::path& model_dir, DetectorArch expected);
  // Its model.json alone, refused as Load refuses it, without the weights (or libtorch).
  static DetectorConfig ReadConfig(const std::filesystem::path& model_dir);
  // Writes weights.pt and model.json (the config, `info`'s keys beside it) atomically.
  void Save(const std::filesystem::path& model_dir, const nlohmann::json& info) const;

  const DetectorConfig& config() const;
  // model.json as loaded or last saved (empty for a fresh network).
  const nlohmann::json& info() const;

  // The next frame of a sequence: P(liquid), CV_32FC1 of input_size_px square. `bgr` is
  // CV_8UC3 of any size (resized here).
  cv::Mat Step(const cv::Mat& bgr);
  void Reset();  // a new sequence: recurrent state and window forgotten

  // How many parameters; a stable hash of their values ("fnv1a64:..."), to compare weights.
  std::int64_t parameter_count() const;
  std::string WeightsHash() const;

  struct Impl;
  Impl& impl() { return *impl_; }  // for the trainer, inside this module

 private:
  explicit DetectorNet(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

}  // namespace decant::learning
