// How well a set of checkerboard views covers what a calibration needs, in the four measures the
// ROS camera calibrator shows as bars: where the board sat across the image (x, y), how much of
// the image it filled (size), and how far it was turned away from the camera (skew). Each view
// is reduced to four numbers in [0, 1]; a measure's coverage is the spread of its values over
// the spread a good set reaches, capped at 1.
#pragma once

#include <array>
#include <vector>

#include <opencv2/core/types.hpp>

#include "decant/calibration/board.h"

namespace decant::calibration {

struct ViewParameters {
  double x = 0.0;     // board centre across the free width, 0 = left edge, 1 = right edge
  double y = 0.0;     // the same down the image
  double size = 0.0;  // sqrt(board area / image area)
  double skew = 0.0;  // 0 = square on to the camera, 1 = corner angle 45 degrees off square
};

// From one view's inner corners (cols * rows, row-major). Throws InputError if the count is wrong.
ViewParameters ParametersOf(const std::vector<cv::Point2f>& corners, const BoardSpec& board,
                            cv::Size image_size);

struct Coverage {
  static constexpr std::array<const char*, 4> kNames{"X", "Y", "Size", "Skew"};
  // The spread each measure should reach (as the ROS calibrator asks: 0.7, 0.7, 0.4, 0.5).
  static constexpr std::array<double, 4> kGoodSpread{0.7, 0.7, 0.4, 0.5};
  std::array<double, 4> progress{};  // [0, 1] each
  int views = 0;
};

Coverage CoverageOf(const std::vector<ViewParameters>& views);

}  // namespace decant::calibration
