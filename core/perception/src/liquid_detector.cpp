#include "decant/perception/liquid_detector.h"

#include <algorithm>
#include <cmath>
#include <iterator>
#include <string>

#include <opencv2/imgproc.hpp>

#include "decant/base/error.h"

namespace decant::perception {

namespace {
constexpr DetectorKind kAllDetectors[] = {DetectorKind::kThermal, DetectorKind::kLstm,
                                          DetectorKind::kCnn, DetectorKind::kMultiFrame};
}  // namespace

const char* ToString(DetectorKind kind) {
  switch (kind) {
    case DetectorKind::kThermal:
      return "thermal";
    case DetectorKind::kLstm:
      return "lstm";
    case DetectorKind::kCnn:
      return "cnn";
    case DetectorKind::kMultiFrame:
      return "mf";
  }
  return "?";
}

std::vector<std::string> DetectorKindNames() {
  std::vector<std::string> names;
  for (DetectorKind k : kAllDetectors)
    names.emplace_back(ToString(k));
  return names;
}

DetectorKind DetectorKindFromString(const std::string& name) {
  for (DetectorKind k : kAllDetectors)
    if (name == ToString(k)) return k;
  std::string choices;
  for (std::size_t i = 0; i < std::size(kAllDetectors); ++i)
    choices += (i == 0                              ? ""
                : i + 1 == std::size(kAllDetectors) ? " or "
                                                    : ", ") +
               std::string(ToString(kAllDetectors[i]));
  throw InputError("detector '" + name + "': expected " + choices);
}

void RoiOptions::Validate() const {
  auto in = [](const char* name, double v, double lo, double hi) {
    if (!(v >= lo && v <= hi))
      throw InputError(std::string("RoiOptions.") + name + " = " + std::to_string(v) +
                       ": expected [" + std::to_string(lo) + ", " + std::to_string(hi) + "]");
  };
  in("grow_up", grow_up, 0.0, 4.0);
  in("grow_side", grow_side, 0.0, 2.0);
  in("grow_down", grow_down, 0.0, 1.0);
}

cv::Rect DetectionRoi(const cv::Mat& regions, const RoiOptions& options) {
  options.Validate();
  if (regions.empty() || regions.type() != CV_8UC1)
    throw InputError("detection region: expected the locator's CV_8UC1 region map");
  const cv::Rect box = cv::boundingRect(regions);
  if (box.area() == 0) throw InputError("detection region: the region map shows no container");
  double x0 = box.x - options.grow_side * box.width;
  double x1 = box.x + box.width + options.grow_side * box.width;
  double y0 = box.y - options.grow_up * box.height;
  double y1 = box.y + box.height + options.grow_down * box.height;
  if (options.square) {
    const double side = std::max(x1 - x0, y1 - y0);
    const double cx = 0.5 * (x0 + x1);
    x0 = cx - 0.5 * side;
    x1 = cx + 0.5 * side;
    // Taller than wide: the extra height goes up, where the stream is.
    y0 = y1 - side;
  }
  const cv::Rect image(0, 0, regions.cols, regions.rows);
  cv::Rect roi(static_cast<int>(std::floor(x0)), static_cast<int>(std::floor(y0)),
               static_cast<int>(std::ceil(x1 - x0)), static_cast<int>(std::ceil(y1 - y0)));
  // Slide a box that leaves the image back in before clipping, so it keeps its size if it can.
  roi.x = std::clamp(roi.x, 0, std::max(0, image.width - roi.width));
  roi.y = std::clamp(roi.y, 0, std::max(0, image.height - roi.height));
  return roi & image;
}

}  // namespace decant::perception
