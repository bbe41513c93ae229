// The least-squares line against fits worked by hand, and its claim: centred sums keep the slope
// of points whose x are large and close (seconds since the epoch).
#include "decant/base/line_fit.h"

#include <array>
#include <cmath>
#include <map>
#include <utility>
#include <vector>

#include <gtest/gtest.h>

namespace decant {
namespace {

TEST(LineFit, MatchesAFitWorkedByHand) {
  // x 0 1 2 3, y 1 3 2 5: mean x 1.5, mean y 2.75; sxx = 2.25 + 0.25 + 0.25 + 2.25 = 5;
  // sxy = (-1.5)(-1.75) + (-0.5)(0.25) + (0.5)(-0.75) + (1.5)(2.25) = 5.5; slope 1.1.
  const std::vector<std::pair<double, double>> xy = {{0, 1}, {1, 3}, {2, 2}, {3, 5}};
  const LineFit f = LineFit::Of(xy);
  EXPECT_EQ(f.n, 4u);
  EXPECT_DOUBLE_EQ(f.mean_x, 1.5);
  EXPECT_DOUBLE_EQ(f.mean_y, 2.75);
  EXPECT_DOUBLE_EQ(f.sxx, 5.0);
  EXPECT_DOUBLE_EQ(f.sxy, 5.5);
  EXPECT_DOUBLE_EQ(f.slope(), 1.1);
  // The intercept follows from the means: 2.75 - 1.1 * 1.5 = 1.1.
  EXPECT_NEAR(f.mean_y - f.slope() * f.mean_x, 1.1, 1e-12);
}

TEST(LineFit, IsExactOnALineAndTakesAnyRangeOfPairs) {
  std::vector<std::array<double, 2>> line;
  for (int i = 0; i < 7; ++i)
    line.push_back({0.5 * i, -2.0 * 0.5 * i + 4.0});
  EXPECT_NEAR(LineFit::Of(line).slope(), -2.0, 1e-12);
  const std::map<double, double> as_map = {{1.0, 10.0}, {2.0, 30.0}};  // binds as [x, y]
  EXPECT_DOUBLE_EQ(LineFit::Of(as_map).slope(), 20.0);
}

TEST(LineFit, KeepsTheSlopeOfLargeCloseTimes) {
  // 30 Hz over a second at 1.7e9 s: raw sums of x^2 (~3e18 each) would leave nothing of sxx.
  std::vector<std::pair<double, double>> xy;
  for (int i = 0; i < 30; ++i) {
    const double t = 1.7e9 + i / 30.0;
    xy.emplace_back(t, 12.5 * (t - 1.7e9) + 100.0);
  }
  const LineFit f = LineFit::Of(xy);
  EXPECT_NEAR(f.slope(), 12.5, 1e-4);
  EXPECT_GT(f.sxx, 0.0);
}

TEST(LineFit, EmptyAndDegenerateInputsSayWhatTheyAre) {
  const LineFit none = LineFit::Of(std::vector<std::pair<double, double>>{});
  EXPECT_EQ(none.n, 0u);
  EXPECT_EQ(none.sxx, 0.0);
  EXPECT_EQ(none.mean_x, 0.0);
  // One x only: sxx is 0, which is how a caller knows not to ask for the slope.
  const LineFit vertical = LineFit::Of(std::vector<std::pair<double, double>>{{2, 1}, {2, 5}});
  EXPECT_EQ(vertical.n, 2u);
  EXPECT_EQ(vertical.sxx, 0.0);
  EXPECT_DOUBLE_EQ(vertical.mean_y, 3.0);
}

}  // namespace
}  // namespace decant
