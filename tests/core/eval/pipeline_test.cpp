// The volume errors every estimate is reported with, against values worked by hand: pairs with
// a value that is not finite (a frame the filter skipped) are left out, not counted as zero.
#include "decant/eval/pipeline.h"

#include <cmath>
#include <limits>
#include <random>
#include <vector>

#include <gtest/gtest.h>

namespace decant::eval {
namespace {

constexpr double kNan = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();

TEST(RmseAndMae, MatchValuesWorkedByHand) {
  // Differences -1, 0, -2, 4: squares 1 + 0 + 4 + 16 = 21 over 4; absolute 1 + 0 + 2 + 4 = 7
  // over 4.
  const std::vector<double> estimate = {1, 2, 3, 4}, truth = {2, 2, 5, 0};
  EXPECT_DOUBLE_EQ(Rmse(estimate, truth), std::sqrt(21.0 / 4.0));
  EXPECT_DOUBLE_EQ(Mae(estimate, truth), 7.0 / 4.0);
  EXPECT_DOUBLE_EQ(Rmse(truth, estimate), Rmse(estimate, truth));  // symmetric
  EXPECT_EQ(Rmse(truth, truth), 0.0);
  // All errors the same size: RMSE equals MAE; otherwise it is larger.
  EXPECT_DOUBLE_EQ(Rmse({1, 5, 9}, {4, 2, 12}), 3.0);
  EXPECT_DOUBLE_EQ(Mae({1, 5, 9}, {4, 2, 12}), 3.0);
  EXPECT_GT(Rmse(estimate, truth), Mae(estimate, truth));
}

TEST(RmseAndMae, LeaveOutPairsThatAreNotFiniteAndReadToTheShorter) {
  // Only the first and last pairs count: errors 1 and 3.
  const std::vector<double> estimate = {1, kNan, 3, 7}, truth = {2, 5, kInf, 4};
  EXPECT_DOUBLE_EQ(Rmse(estimate, truth), std::sqrt((1.0 + 9.0) / 2.0));
  EXPECT_DOUBLE_EQ(Mae(estimate, truth), 2.0);
  // A ground truth shorter than the estimates: the frames both have.
  EXPECT_DOUBLE_EQ(Mae({1, 2, 3, 100}, {1, 2, 5}), 2.0 / 3.0);
  // Nothing to compare: NaN, never 0.
  EXPECT_TRUE(std::isnan(Rmse({}, {})));
  EXPECT_TRUE(std::isnan(Mae({kNan}, {1.0})));
}

TEST(RmseAndMae, AgreeWithAPlainSumOnRandomSeries) {
  std::mt19937 rng(13);
  std::normal_distribution<double> n(0.0, 10.0);
  std::vector<double> a, b;
  double squares = 0.0, absolute = 0.0;
  for (int i = 0; i < 500; ++i) {
    a.push_back(200.0 + n(rng));
    b.push_back(200.0 + n(rng));
    squares += (a.back() - b.back()) * (a.back() - b.back());
    absolute += std::abs(a.back() - b.back());
  }
  EXPECT_NEAR(Rmse(a, b), std::sqrt(squares / 500.0), 1e-9);
  EXPECT_NEAR(Mae(a, b), absolute / 500.0, 1e-9);
}

}  // namespace
}  // namespace decant::eval
