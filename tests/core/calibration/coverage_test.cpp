#include "decant/calibration/coverage.h"

#include <gtest/gtest.h>

#include "decant/base/error.h"
#include "support/test_support.h"

namespace decant::calibration {
namespace {

// The inner corners of an 8x6 board drawn square on, its first corner at `origin`, `pitch` px
// apart, with its columns leaning by `shear` px per row (a board turned away from the camera).
std::vector<cv::Point2f> Board(cv::Point2f origin, float pitch, float shear = 0.0f) {
  std::vector<cv::Point2f> corners;
  for (int r = 0; r < 6; ++r) {
    for (int c = 0; c < 8; ++c)
      corners.emplace_back(origin.x + c * pitch + r * shear, origin.y + r * pitch);
  }
  return corners;
}

TEST(Coverage, OneViewsParametersSayWhereItIs) {
  const BoardSpec board = ParseBoard("8x6", 0.03);
  const cv::Size image(640, 480);
  // 7 x 5 squares of 40 px: 280 x 200 px, centred.
  const ViewParameters centre = ParametersOf(Board({180, 140}, 40), board, image);
  EXPECT_NEAR(centre.x, 0.5, 0.02);
  EXPECT_NEAR(centre.y, 0.5, 0.05);
  EXPECT_NEAR(centre.size, std::sqrt(280.0 * 200.0 / (640.0 * 480.0)), 1e-6);
  EXPECT_NEAR(centre.skew, 0.0, 1e-6);
  const ViewParameters left = ParametersOf(Board({0, 140}, 40), board, image);
  EXPECT_LT(left.x, 0.1);
  const ViewParameters leaning = ParametersOf(Board({180, 140}, 40, 15), board, image);
  EXPECT_GT(leaning.skew, 0.3);
  EXPECT_THROW_WITH(ParametersOf(Board({0, 0}, 40), ParseBoard("9x6", 0.03), image), InputError,
                    "48 corners for a 9x6 board");
}

TEST(Coverage, SpreadOverTheGoodSpreadCappedAtOne) {
  const BoardSpec board = ParseBoard("8x6", 0.03);
  const cv::Size image(640, 480);
  EXPECT_EQ(CoverageOf({}).progress[0], 0.0);
  const auto one = CoverageOf({ParametersOf(Board({180, 140}, 40), board, image)});
  for (double p : one.progress)
    EXPECT_EQ(p, 0.0);  // a single view spreads over nothing
  const auto sides = CoverageOf({ParametersOf(Board({0, 140}, 40), board, image),
                                 ParametersOf(Board({359, 140}, 40), board, image)});
  EXPECT_DOUBLE_EQ(sides.progress[0], 1.0);  // left edge to right edge
  EXPECT_LT(sides.progress[1], 0.05);        // both at the same height
  EXPECT_EQ(sides.views, 2);
}

}  // namespace
}  // namespace decant::calibration
