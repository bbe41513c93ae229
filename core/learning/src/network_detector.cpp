#include "decant/learning/network_detector.h"

#include <fstream>

#include <nlohmann/json.hpp>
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

fs::path TrainedDetector(const fs::path& volume_model_dir, const fs::path& models_dir) {
  fs::path dir = volume_model_dir.lexically_normal();
  if (dir.filename().empty()) dir = dir.parent_path();  // "models/mf-det/"
  std::ifstream in(dir / "model.json");
  const nlohmann::json info = nlohmann::json::parse(in, nullptr, /*allow_exceptions=*/false);
  if (!info.is_object() || !info.contains("detector") || !info["detector"].is_string()) return {};
  const std::string name = info["detector"].get<std::string>();
  // A name, never a path: a model file cannot point outside these two folders.
  if (name.empty() || fs::path(name).filename() != fs::path(name) || name == "." || name == "..")
    return {};
  for (const fs::path& found : {dir.parent_path() / name, models_dir / name})
    if (fs::is_regular_file(found / "model.json")) return found;
  return {};
}

}  // namespace decant::learning
