// A colour network as the engine's liquid detector: each frame's RGB image is cropped to the
// region of interest around the located container (perception::DetectionRoi), run through the
// network (the LSTM-CNN carries its state from frame to frame), and its P(liquid) put back into
// RGB pixels (0 outside the region). Needs no thermal image.
#pragma once

#include <filesystem>
#include <memory>

#include <opencv2/core/types.hpp>

#include "decant/learning/detector_net.h"
#include "decant/perception/liquid_detector.h"

namespace decant::learning {

class NetworkDetector final : public perception::LiquidDetector {
 public:
  // `roi` must lie inside the RGB image of every frame.
  NetworkDetector(DetectorNet net, cv::Rect roi);
  cv::Mat Detect(const sensors::Frame& frame) override;
  void Reset() override { net_.Reset(); }
  unsigned channels() const override { return 1; }  // RGB only
  const DetectorNet& net() const { return net_; }
  const cv::Rect& roi() const { return roi_; }

 private:
  DetectorNet net_;
  cv::Rect roi_;
};

// P(liquid) over the whole image from a network over `roi` (used by NetworkDetector and by the
// offline `decant-cli detect`).
cv::Mat DetectInRoi(DetectorNet& net, const cv::Mat& bgr, const cv::Rect& roi);

// A model by name (a directory under `models_dir`) or a path to a model directory.
std::filesystem::path ResolveModel(const std::string& name_or_dir,
                                   const std::filesystem::path& models_dir);

// The detector whose detections a volume network was trained on, as its model.json names it
// ("detector"): a model directory of that name beside the network's own, else under
// `models_dir`. Empty when the file names none or neither place holds it. A volume network reads
// the detections it was trained on, so this is its detector unless one is asked for.
std::filesystem::path TrainedDetector(const std::filesystem::path& volume_model_dir,
                                      const std::filesystem::path& models_dir);

}  // namespace decant::learning
