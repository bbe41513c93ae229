// Raw thermal counts to Celsius (°C = raw × kelvin_per_count + offset − 273.15) against values
// worked by hand, and the false-colour pictures ranged over valid pixels only.
#include "decant/sensors/thermal_image.h"

#include <gtest/gtest.h>
#include <opencv2/core.hpp>

#include "decant/sensors/frame.h"

namespace decant::sensors {
namespace {

TEST(ThermalScale, ConvertsCountsAndBackByHand) {
  const ThermalScale s;  // 0.01 K a count, no offset
  EXPECT_NEAR(s.ToCelsius(29315), 20.0, 1e-9);
  EXPECT_NEAR(s.ToCelsius(0), -273.15, 1e-9);
  EXPECT_NEAR(s.ToCelsius(65535), 382.2, 1e-9);
  EXPECT_NEAR(s.ToRaw(37.0), 31015.0, 1e-9);
  const ThermalScale other{0.04, 100.0};  // 5000 * 0.04 + 100 - 273.15 = 26.85
  EXPECT_NEAR(other.ToCelsius(5000), 26.85, 1e-9);
  for (double c : {-40.0, 0.0, 26.85, 95.5})
    EXPECT_NEAR(other.ToCelsius(other.ToRaw(c)), c, 1e-9);
}

TEST(ThermalToCelsius, IsTheScalePerPixelAsFloats) {
  cv::Mat raw(2, 3, CV_16UC1);
  raw.at<std::uint16_t>(0, 0) = 0;
  raw.at<std::uint16_t>(0, 1) = 29315;
  raw.at<std::uint16_t>(0, 2) = 31015;
  raw.at<std::uint16_t>(1, 0) = 65535;
  raw.at<std::uint16_t>(1, 1) = 27315;
  raw.at<std::uint16_t>(1, 2) = 1;
  const cv::Mat c = ThermalToCelsius(raw, ThermalScale{});
  ASSERT_EQ(c.type(), CV_32FC1);
  ASSERT_EQ(c.size(), raw.size());
  EXPECT_NEAR(c.at<float>(0, 0), -273.15f, 1e-3);
  EXPECT_NEAR(c.at<float>(0, 1), 20.0f, 1e-3);
  EXPECT_NEAR(c.at<float>(0, 2), 37.0f, 1e-3);
  EXPECT_NEAR(c.at<float>(1, 0), 382.2f, 1e-3);
  EXPECT_NEAR(c.at<float>(1, 1), 0.0f, 1e-3);
  EXPECT_NEAR(c.at<float>(1, 2), -273.14f, 1e-3);
  const cv::Mat offset = ThermalToCelsius(raw, ThermalScale{0.04, 100.0});
  EXPECT_NEAR(offset.at<float>(0, 1), 29315 * 0.04 + 100.0 - 273.15, 1e-2);
}

TEST(ColouriseThermal, RangesOverValidPixelsColdDarkHotBright) {
  cv::Mat raw(4, 4, CV_16UC1, cv::Scalar(0));  // 0: no reading, outside the range
  raw.at<std::uint16_t>(1, 1) = 29315;         // 20 C
  raw.at<std::uint16_t>(2, 2) = 30315;         // 30 C
  raw.at<std::uint16_t>(3, 3) = 29815;         // 25 C
  double lo = 0, hi = 0;
  const cv::Mat img = ColouriseThermal(raw, ThermalScale{}, &lo, &hi);
  EXPECT_NEAR(lo, 20.0, 1e-3);
  EXPECT_NEAR(hi, 30.0, 1e-3);
  ASSERT_EQ(img.type(), CV_8UC3);
  ASSERT_EQ(img.size(), raw.size());
  const auto brightness = [&](int r, int c) {
    const cv::Vec3b p = img.at<cv::Vec3b>(r, c);
    return p[0] + p[1] + p[2];
  };
  EXPECT_LT(brightness(1, 1), brightness(3, 3));  // inferno: dark when cold ...
  EXPECT_LT(brightness(3, 3), brightness(2, 2));  // ... bright when hot
  // A rig with no thermal camera: nothing, and a range of 0 to 0.
  lo = hi = 5.0;
  EXPECT_TRUE(ColouriseThermal(cv::Mat(), ThermalScale{}, &lo, &hi).empty());
  EXPECT_EQ(lo, 0.0);
  EXPECT_EQ(hi, 0.0);
}

TEST(ColouriseDepth, InvalidPixelsAreBlackAndTheRangeIsTheValidOnes) {
  cv::Mat d(3, 3, CV_16UC1, cv::Scalar(0));
  d.at<std::uint16_t>(0, 0) = 400;
  d.at<std::uint16_t>(1, 1) = 900;
  double lo = 0, hi = 0;
  const cv::Mat img = ColouriseDepth(d, &lo, &hi);
  EXPECT_EQ(lo, 400.0);
  EXPECT_EQ(hi, 900.0);
  ASSERT_EQ(img.type(), CV_8UC3);
  EXPECT_EQ(img.at<cv::Vec3b>(2, 2), cv::Vec3b(0, 0, 0));
  EXPECT_NE(img.at<cv::Vec3b>(0, 0), cv::Vec3b(0, 0, 0));
  EXPECT_NE(img.at<cv::Vec3b>(0, 0), img.at<cv::Vec3b>(1, 1));
  // No return anywhere (water): all black, range 0 to 0.
  const cv::Mat none = ColouriseDepth(cv::Mat(3, 3, CV_16UC1, cv::Scalar(0)), &lo, &hi);
  EXPECT_EQ(cv::countNonZero(none.reshape(1)), 0);
  EXPECT_EQ(lo, 0.0);
  EXPECT_EQ(hi, 0.0);
}

}  // namespace
}  // namespace decant::sensors
