// Thermal frames for people: raw counts to Celsius, and a colour-mapped picture auto-ranged over
// the valid (non-zero) pixels, as the preview and the GUI show them.
#pragma once

#include <opencv2/core/mat.hpp>

#include "decant/sensors/frame.h"

namespace decant::sensors {

// CV_32FC1 Celsius from CV_16UC1 raw counts.
cv::Mat ThermalToCelsius(const cv::Mat& raw, const ThermalScale& scale);

// CV_8UC3 (BGR, inferno) spanning the valid pixels' range, which is reported in lo_c and hi_c.
// An empty `raw` (a rig with no thermal camera) gives an empty image and a range of 0 to 0.
cv::Mat ColouriseThermal(const cv::Mat& raw, const ThermalScale& scale, double* lo_c = nullptr,
                         double* hi_c = nullptr);

// CV_8UC3 (BGR, viridis) of a CV_16UC1 depth image in mm over its valid (non-zero) pixels, whose
// range is reported in lo_mm and hi_mm; invalid pixels are black.
cv::Mat ColouriseDepth(const cv::Mat& depth_mm, double* lo_mm = nullptr, double* hi_mm = nullptr);

}  // namespace decant::sensors
