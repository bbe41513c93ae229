// Per-pixel precision and recall, against a six-pixel example worked by hand (and by
// scikit-learn's average_precision_score, which gives the same 11/12):
//
//   score  200 100  50      truth  1 1 0
//          255   0 150             1 0 0
//
// From the highest score down: 255 (+), 200 (+), 150 (-), 100 (+), 50 (-), 0 (-), so precision and
// recall at each level are 1 & 1/3, 1 & 2/3, 2/3 & 2/3, 3/4 & 1, 3/5 & 1, 1/2 & 1, and the average
// precision is 1/3 · 1 + 1/3 · 1 + 1/3 · 3/4 = 11/12.
#include "decant/eval/detection.h"

#include <gtest/gtest.h>
#include <opencv2/core.hpp>

#include "decant/base/error.h"
#include "support/test_support.h"

namespace decant::eval {
namespace {

cv::Mat Score() {
  return (cv::Mat_<unsigned char>(2, 3) << 200, 100, 50, 255, 0, 150);
}
cv::Mat Truth() {
  return (cv::Mat_<unsigned char>(2, 3) << 255, 255, 0, 255, 0, 0);
}

TEST(PrecisionRecall, CurveAndAveragePrecisionMatchTheHandWorkedExample) {
  PrecisionRecall pr;
  pr.Add(Score(), Truth());
  EXPECT_EQ(pr.positives(), 3);
  const std::vector<PrecisionRecall::Point> curve = pr.Curve();
  const std::vector<PrecisionRecall::Point> expected = {
      {255, 1.0, 1.0 / 3}, {200, 1.0, 2.0 / 3}, {150, 2.0 / 3, 2.0 / 3},
      {100, 3.0 / 4, 1.0}, {50, 3.0 / 5, 1.0},  {0, 1.0 / 2, 1.0}};
  ASSERT_EQ(curve.size(), expected.size());  // only the levels that occur
  for (std::size_t i = 0; i < curve.size(); ++i) {
    EXPECT_NEAR(curve[i].threshold, expected[i].threshold / 255.0, 1e-12) << i;
    EXPECT_NEAR(curve[i].precision, expected[i].precision, 1e-12) << i;
    EXPECT_NEAR(curve[i].recall, expected[i].recall, 1e-12) << i;
  }
  ASSERT_TRUE(pr.AveragePrecision().has_value());
  EXPECT_NEAR(*pr.AveragePrecision(), 11.0 / 12.0, 1e-12);
}

TEST(PrecisionRecall, IoUAtAThresholdMatchesTheHandWorkedExample) {
  PrecisionRecall pr;
  pr.Add(Score(), Truth());
  // >= 0.5 (level 128 and up): 255, 200 right, 150 wrong, 100 missed: 2 / (2 + 1 + 1).
  EXPECT_NEAR(pr.IoU(0.5), 0.5, 1e-12);
  EXPECT_NEAR(pr.IoU(), 0.5, 1e-12);
  // >= 0.3 (level 77 and up): all three found, 150 wrong: 3 / 4.
  EXPECT_NEAR(pr.IoU(0.3), 0.75, 1e-12);
  // >= 0: every pixel called liquid: 3 / 6. >= 1: only 255: 1 / 3.
  EXPECT_NEAR(pr.IoU(0.0), 0.5, 1e-12);
  EXPECT_NEAR(pr.IoU(1.0), 1.0 / 3.0, 1e-12);
  // A threshold at a level counts that level: 200 / 255 takes 200 in.
  EXPECT_NEAR(pr.IoU(200.0 / 255.0), 2.0 / 3.0, 1e-12);
}

TEST(PrecisionRecall, FloatScoresAreTheirLevelsAndAMaskLimitsThePixels) {
  cv::Mat as_float;
  Score().convertTo(as_float, CV_32FC1, 1.0 / 255.0);
  PrecisionRecall bytes, floats;
  bytes.Add(Score(), Truth());
  floats.Add(as_float, Truth());
  EXPECT_EQ(*floats.AveragePrecision(), *bytes.AveragePrecision());
  EXPECT_EQ(floats.Curve().size(), bytes.Curve().size());
  // Without the 255-scored positive: 200 (+), 150 (-), 100 (+), 50 (-), 0 (-) over 2 positives:
  // AP = 1/2 · 1 + 1/2 · 2/3 = 5/6.
  const cv::Mat where = (cv::Mat_<unsigned char>(2, 3) << 1, 1, 1, 0, 1, 1);
  PrecisionRecall masked;
  masked.Add(Score(), Truth(), where);
  EXPECT_EQ(masked.positives(), 2);
  EXPECT_NEAR(*masked.AveragePrecision(), 5.0 / 6.0, 1e-12);
}

TEST(PrecisionRecall, MergingIsAddingThePixelsOfBoth) {
  PrecisionRecall a, b, both;
  const cv::Mat other_score = (cv::Mat_<unsigned char>(1, 4) << 10, 240, 240, 90);
  const cv::Mat other_truth = (cv::Mat_<unsigned char>(1, 4) << 255, 0, 255, 0);
  a.Add(Score(), Truth());
  b.Add(other_score, other_truth);
  both.Add(Score(), Truth());
  both.Add(other_score, other_truth);
  a.Merge(b);
  EXPECT_EQ(a.positives(), 5);
  EXPECT_EQ(*a.AveragePrecision(), *both.AveragePrecision());
  EXPECT_EQ(a.IoU(0.4), both.IoU(0.4));
  ASSERT_EQ(a.Curve().size(), both.Curve().size());
}

TEST(PrecisionRecall, WithoutLiquidThereIsNoAveragePrecision) {
  PrecisionRecall pr;
  EXPECT_FALSE(pr.AveragePrecision().has_value());
  EXPECT_TRUE(pr.Curve().empty());
  EXPECT_EQ(pr.IoU(), 1.0);  // nothing to find, nothing found
  pr.Add(cv::Mat(2, 2, CV_8UC1, cv::Scalar(0)), cv::Mat(2, 2, CV_8UC1, cv::Scalar(0)));
  EXPECT_FALSE(pr.AveragePrecision().has_value());
  EXPECT_EQ(pr.IoU(0.5), 1.0);
  EXPECT_EQ(pr.IoU(0.0), 0.0);  // everything called liquid, none is
}

TEST(PrecisionRecall, RefusesImagesThatDoNotMatch) {
  PrecisionRecall pr;
  const cv::Mat truth = Truth();
  EXPECT_THROW_WITH(pr.Add(cv::Mat(3, 2, CV_8UC1), truth), InputError, "precision-recall",
                    "same size");
  EXPECT_THROW(pr.Add(cv::Mat(2, 3, CV_16UC1), truth), InputError);
  EXPECT_THROW(pr.Add(Score(), cv::Mat(2, 3, CV_8UC3)), InputError);
  EXPECT_THROW(pr.Add(Score(), truth, cv::Mat(1, 3, CV_8UC1)), InputError);
  EXPECT_THROW(pr.Add(Score(), truth, cv::Mat(2, 3, CV_32FC1)), InputError);
  EXPECT_EQ(pr.positives(), 0) << "a refused image was counted";
}

}  // namespace
}  // namespace decant::eval
