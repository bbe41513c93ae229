// The paper's model-free volume networks (Schenck & Fox 2017, section IV-B): from a crop around
// the target container of the colour detector's heatmap (alone, or with the colour or the depth
// image appended channel-wise) to a distribution over 100 volume classes for 0-400 ml. On
// libtorch behind a pimpl: no torch header is reachable from here.
//
// Every architecture starts with the detectors' tower (5 convolutions, ReLU after each, 2x2 max
// pooling with stride 2 after the first three; see detector_net.h), then:
//   kCnn         the single-frame CNN: 3 fully connected layers (256, 256, classes), ReLU after
//                the first two, 10 % dropout after each in training.
//   kMultiFrame  the multi-frame CNN: the tower over a window of frames, concatenated
//                channel-wise, one more convolution (32 5x5, ReLU), then the same 3 layers. Each
//                frame's tower output is kept, so a new frame runs the tower once.
//   kLstm        the LSTM-CNN: the single-frame CNN with its first fully connected layer replaced
//                by an LSTM whose gates are 256 wide; its states carry from frame to frame.
//
// Inputs are 8-bit: the detection as P(liquid) x 255, the colour image as BGR, the depth as
// EncodeDepth's relative depth; each channel normalised as (v / 255 - 0.5) / 0.25.
#pragma once

#include <cstdint>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>
#include <opencv2/core/mat.hpp>
#include <opencv2/core/types.hpp>

namespace decant::learning {

enum class VolumeArch { kCnn, kMultiFrame, kLstm };
const char* ToString(VolumeArch arch);  // "cnn", "mf", "lstm"
VolumeArch VolumeArchFromString(const std::string& name);

// What the network sees beside the detection.
enum class VolumeInputs { kDetection, kDetectionRgb, kDetectionDepth };
const char* ToString(VolumeInputs inputs);  // "det", "rgb", "depth"
VolumeInputs VolumeInputsFromString(const std::string& name);
int Channels(VolumeInputs inputs);  // 1, 4 (detection then BGR), 2 (detection then depth)

struct VolumeNetConfig {
  VolumeArch arch = VolumeArch::kMultiFrame;
  VolumeInputs inputs = VolumeInputs::kDetection;
  int input_size_px = 160;  // the paper's 160x160 crop; a multiple of 8 in [32, 256]
  int window = 32;          // kMultiFrame: frames per window, [2, 32]
  int window_stride = 1;    // kMultiFrame: frames between the window's members, [1, 16]
  int classes = 100;        // over [0, max_ml); [10, 400]
  double max_ml = 400.0;    // (0, 5000]

  // "mf-det", "lstm-rgb", ...: the paper's names for the nine variants.
  std::string Name() const;
  double class_width_ml() const { return max_ml / classes; }
  int ClassOf(double volume_ml) const;  // clamped to [0, classes)
  double ClassCentre(int k) const { return (k + 0.5) * class_width_ml(); }

  void Validate() const;  // throws InputError naming the field
  nlohmann::json ToJson() const;
  static VolumeNetConfig FromJson(const nlohmann::json& j, const std::string& where);
  // A model directory's config alone, without its weights (model.json, "kind": "volume").
  static VolumeNetConfig Read(const std::filesystem::path& model_dir);
};

// The depth crop as 8 bits relative to its own median: 128 + (d - median) / 2 mm, clamped to
// [1, 255]; 0 where the depth is missing. Distance-free, so a container on a nearer table reads
// alike, and still the container's shape.
cv::Mat EncodeDepth(const cv::Mat& depth_mm);

// One frame's network input, CV_8UC(Channels(inputs)) of `size_px` square: the detection
// (CV_32FC1 in [0, 1] or CV_8UC1, in RGB pixels), and the BGR and registered depth (CV_16UC1 mm)
// when the inputs need them, each cropped to `roi` and resized. Throws InputError naming what is
// missing or of the wrong type or size.
cv::Mat MakeVolumeInput(VolumeInputs inputs, int size_px, const cv::Rect& roi,
                        const cv::Mat& detection, const cv::Mat& bgr = cv::Mat(),
                        const cv::Mat& depth_mm = cv::Mat());

class VolumeNet;
// The counts the HMM's observation is built from (estimation::ModelFreeObserver): the model's
// confusion, or all zeros (trust the network's own reading) for a model saved without one.
std::vector<std::vector<double>> ObservationCounts(const VolumeNet& net);

class VolumeNet {
 public:
  VolumeNet(const VolumeNetConfig& config, std::uint64_t seed);
  ~VolumeNet();
  VolumeNet(VolumeNet&&) noexcept;
  VolumeNet& operator=(VolumeNet&&) noexcept;
  VolumeNet(const VolumeNet&) = delete;
  VolumeNet& operator=(const VolumeNet&) = delete;

  // A model directory (model.json with "kind": "volume", weights.pt). Throws InputError naming
  // the file when it is missing, of another kind or format version, or the weights do not fit.
  static VolumeNet Load(const std::filesystem::path& model_dir);
  // Its model.json alone, refused as Load refuses it, without the weights (or libtorch).
  static VolumeNetConfig ReadConfig(const std::filesystem::path& model_dir);
  // Writes weights.pt and model.json (the config, `info`'s keys beside it) atomically.
  void Save(const std::filesystem::path& model_dir, const nlohmann::json& info) const;

  const VolumeNetConfig& config() const;
  const nlohmann::json& info() const;  // model.json as loaded or last saved
  // The sequence-level confusion the HMM needs (see estimation::ModelFreeObserver): counts[k][j]
  // of frames the network put in class k (soft: its probability) whose reference volume was in
  // class j. Empty until set (the trainer sets it from held-out sequences).
  const std::vector<std::vector<double>>& confusion() const;
  void SetConfusion(std::vector<std::vector<double>> counts);

  // The next frame of a sequence (MakeVolumeInput's output): P(volume class), `classes` values
  // summing to 1; NaN throughout if the network produced a non-finite value.
  std::vector<double> Step(const cv::Mat& input);
  void Reset();  // a new sequence: the LSTM's state and the window forgotten

  // Starts the tower (the convolutions every variant shares) from another network's, trained:
  // the multi-frame and LSTM networks fine-tune a single-frame network's tower rather than learn
  // their own from nothing. The crop's size may differ (the tower is convolutions alone); throws
  // InputError when the inputs differ.
  void CopyTowerFrom(const VolumeNet& other);

  std::int64_t parameter_count() const;
  std::string WeightsHash() const;

  struct Impl;
  Impl& impl() { return *impl_; }  // for the trainer, inside this module

 private:
  explicit VolumeNet(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

}  // namespace decant::learning
