#include "decant/sensors/thermal_image.h"

#include <algorithm>

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

namespace decant::sensors {

cv::Mat ThermalToCelsius(const cv::Mat& raw, const ThermalScale& scale) {
  cv::Mat celsius;
  raw.convertTo(celsius, CV_32F, scale.kelvin_per_count, scale.offset_kelvin - 273.15);
  return celsius;
}

cv::Mat ColouriseThermal(const cv::Mat& raw, const ThermalScale& scale, double* lo_c,
                         double* hi_c) {
  if (raw.empty()) {
    if (lo_c != nullptr) *lo_c = 0.0;
    if (hi_c != nullptr) *hi_c = 0.0;
    return {};
  }
  const cv::Mat celsius = ThermalToCelsius(raw, scale);
  double lo = 0.0, hi = 0.0;
  cv::minMaxLoc(celsius, &lo, &hi, nullptr, nullptr, raw > 0);
  const double span = std::max(hi - lo, 1e-3);
  cv::Mat t8, coloured;
  celsius.convertTo(t8, CV_8U, 255.0 / span, -lo * 255.0 / span);
  cv::applyColorMap(t8, coloured, cv::COLORMAP_INFERNO);
  if (lo_c != nullptr) *lo_c = lo;
  if (hi_c != nullptr) *hi_c = hi;
  return coloured;
}

cv::Mat ColouriseDepth(const cv::Mat& depth_mm, double* lo_mm, double* hi_mm) {
  double lo = 0.0, hi = 0.0;
  const cv::Mat valid = depth_mm > 0;
  if (cv::countNonZero(valid) > 0) cv::minMaxLoc(depth_mm, &lo, &hi, nullptr, nullptr, valid);
  const double span = std::max(hi - lo, 1.0);
  cv::Mat d8, coloured;
  depth_mm.convertTo(d8, CV_8U, 255.0 / span, -lo * 255.0 / span);
  cv::applyColorMap(d8, coloured, cv::COLORMAP_VIRIDIS);
  coloured.setTo(cv::Scalar::all(0), ~valid);
  if (lo_mm != nullptr) *lo_mm = lo;
  if (hi_mm != nullptr) *hi_mm = hi;
  return coloured;
}

}  // namespace decant::sensors
