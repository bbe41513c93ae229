#include "decant/learning/network_detector.h"

#include <opencv2/imgproc.hpp>

#include "decant/base/error.h"

namespace decant::learning {
namespace fs = std::filesystem;

cv::Mat DetectInRoi(DetectorNet& net, const cv::Mat& bgr, const cv::Rect& roi) {
  if (bgr.empty() || bgr.type() != CV_8UC3)
    throw InputError("network detector: expected an 8-bit BGR image");
  if ((roi & cv::Rect(0, 0, bgr.cols, bgr.rows)) != roi || roi.area() == 0)
    throw InputError("network detector: the region of interest lies outside the image");
  const cv::Mat p = net.Step(bgr(roi));
  cv::Mat out(bgr.size(), CV_32FC1, cv::Scalar(0));
  cv::resize(p, out(roi), roi.size(), 0, 0, cv::INTER_LINEAR);
  return out;
}

NetworkDetector::NetworkDetector(DetectorNet net, cv::Rect roi) : net_(std::move(net)), roi_(roi) {
  if (roi_.area() <= 0) throw InputError("network detector: empty region of interest");
}

cv::Mat NetworkDetector::Detect(const sensors::Frame& frame) {
  if (frame.rgb.empty()) return {};
  return DetectInRoi(net_, frame.rgb, roi_);
}

fs::path ResolveModel(const std::string& name_or_dir, const fs::path& models_dir) {
  if (name_or_dir.empty()) throw InputError("--model: empty");
  const fs::path as_path(name_or_dir);
  if (fs::is_directory(as_path) && fs::exists(as_path / "model.json")) return as_path;
  const fs::path shipped = models_dir / name_or_dir;
  if (fs::is_directory(shipped) && fs::exists(shipped / "model.json")) return shipped;
  throw InputError("--model '" + name_or_dir + "': neither a model directory nor a model in '" +
                   models_dir.string() + "'");
}

}  // namespace decant::learning
