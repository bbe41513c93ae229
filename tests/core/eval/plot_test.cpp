// The plotting helper by its pixels: data mapped through ToPixel must land in its series' colour,
// bars must reach their value on the axis, gaps must stay gaps, and the plots built on it
// (precision-recall, RMSE per method) must carry their series' colours.
#include "decant/eval/plot.h"
#include "decant/sensors/image_file.h"

#include <cmath>
#include <filesystem>
#include <limits>

#include <gtest/gtest.h>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include "decant/base/error.h"
#include "decant/eval/detection.h"
#include "decant/eval/pipeline.h"
#include "decant/eval/volume.h"
#include "support/test_support.h"

namespace decant::eval {
namespace {

const cv::Scalar kRed(0, 0, 255), kGreen(0, 200, 0), kBlue(255, 0, 0), kBlack(0, 0, 0);
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();

bool Near(const cv::Vec3b& px, const cv::Scalar& c, int tolerance) {
  for (int k = 0; k < 3; ++k)
    if (std::abs(px[k] - static_cast<int>(c[k])) > tolerance) return false;
  return true;
}

// Whether a pixel in the 3x3 around `at` is `colour` (anti-aliased lines blend at their edges).
bool ColourNear(const cv::Mat& img, cv::Point at, const cv::Scalar& colour, int tolerance = 40) {
  for (int dy = -1; dy <= 1; ++dy)
    for (int dx = -1; dx <= 1; ++dx) {
      const cv::Point p = at + cv::Point(dx, dy);
      if (p.x >= 0 && p.y >= 0 && p.x < img.cols && p.y < img.rows &&
          Near(img.at<cv::Vec3b>(p), colour, tolerance))
        return true;
    }
  return false;
}

int CountColour(const cv::Mat& img, const cv::Scalar& colour, cv::Rect where = {},
                int tolerance = 40) {
  if (where.empty()) where = cv::Rect(0, 0, img.cols, img.rows);
  int n = 0;
  for (int y = where.y; y < where.y + where.height; ++y)
    for (int x = where.x; x < where.x + where.width; ++x)
      if (Near(img.at<cv::Vec3b>(y, x), colour, tolerance)) ++n;
  return n;
}

PlotOptions Small() {
  PlotOptions o;
  o.width_px = 320;
  o.height_px = 240;
  o.legend = LegendPlace::kNone;
  return o;
}

Plot Numeric(const PlotOptions& options = Small()) {
  Plot plot("test", options);
  plot.SetXAxis({"x", 0.0, 10.0});
  plot.SetYAxis({"y", 0.0, 10.0});
  return plot;
}

TEST(Plot, ToPixelPutsTheAxesEndsOnTheFrameCorners) {
  const Plot plot = Numeric();
  const cv::Rect r = plot.PlotArea();
  EXPECT_EQ(r, cv::Rect(70, 50, 320 - 70 - 20, 240 - 50 - 60));
  EXPECT_EQ(plot.ToPixel(0, 0), cv::Point(r.x, r.y + r.height - 1));
  EXPECT_EQ(plot.ToPixel(10, 10), cv::Point(r.x + r.width - 1, r.y));
  // Half of 229 and of 129 px from the top left, rounded up.
  EXPECT_EQ(plot.ToPixel(5, 5), cv::Point(r.x + 115, r.y + 65));
}

TEST(Plot, ALineIsDrawnInItsColourWhereItsDataAre) {
  Plot plot = Numeric();
  plot.AddLine("", {0, 10}, {2, 8}, kRed, 3);
  const cv::Mat img = plot.Render();
  EXPECT_TRUE(ColourNear(img, plot.ToPixel(5, 5), kRed));
  EXPECT_TRUE(ColourNear(img, plot.ToPixel(2.5, 3.5), kRed));
  EXPECT_FALSE(ColourNear(img, plot.ToPixel(5, 2), kRed));
  EXPECT_FALSE(ColourNear(img, plot.ToPixel(5, 8), kRed));
}

TEST(Plot, PointsAreDiscsAtTheirDataAndOutOfRangeOnesAreLeftOut) {
  Plot inside = Numeric();
  inside.AddPoints("", {2}, {8}, kBlue, 4);
  Plot with_outside = Numeric();
  with_outside.AddPoints("", {2, 20, 5}, {8, 5, -3}, kBlue, 4);
  const cv::Mat a = inside.Render(), b = with_outside.Render();
  EXPECT_TRUE(Near(a.at<cv::Vec3b>(inside.ToPixel(2, 8)), kBlue, 0));
  EXPECT_GT(CountColour(a, kBlue), 20);
  EXPECT_EQ(CountColour(b, kBlue), CountColour(a, kBlue));
}

TEST(Plot, NonFiniteValuesAreGapsNeverCorners) {
  Plot plot = Numeric();
  plot.AddLine("", {0, 1, 2, 3, 4, 5}, {1, 2, kNaN, 4, 5, kInf}, kRed, 3);
  plot.AddPoints("", {kNaN, 3, kInf}, {5, kNaN, 5}, kBlue, 4);
  const cv::Mat img = plot.Render();
  EXPECT_TRUE(ColourNear(img, plot.ToPixel(0.5, 1.5), kRed));
  EXPECT_TRUE(ColourNear(img, plot.ToPixel(3.5, 4.5), kRed));
  EXPECT_FALSE(ColourNear(img, plot.ToPixel(1.5, 2), kRed));
  EXPECT_FALSE(ColourNear(img, plot.ToPixel(4.5, 7), kRed));
  EXPECT_FALSE(ColourNear(img, plot.ToPixel(5, 8), kRed));
  EXPECT_EQ(CountColour(img, kBlue), 0);
  const cv::Rect r = plot.PlotArea();
  for (const cv::Point corner : {r.tl(), r.br() - cv::Point(1, 1), cv::Point(r.x, r.br().y - 1),
                                 cv::Point(r.br().x - 1, r.y), cv::Point(0, 0)}) {
    const cv::Rect around =
        cv::Rect(corner - cv::Point(6, 6), cv::Size(13, 13)) & cv::Rect(0, 0, img.cols, img.rows);
    EXPECT_EQ(CountColour(img, kRed, around), 0) << corner;
  }
}

TEST(Plot, LinesFarOffTheAxesAreClippedAtTheFrame) {
  Plot plot = Numeric();
  plot.AddLine("", {5, 5}, {5, 1e300}, kRed, 3);
  plot.AddLine("", {-1e300, 1e300}, {2, 2}, kGreen, 3);
  const cv::Mat img = plot.Render();
  const cv::Rect r = plot.PlotArea();
  EXPECT_TRUE(ColourNear(img, plot.ToPixel(5, 7), kRed));
  EXPECT_TRUE(ColourNear(img, plot.ToPixel(5, 9.9), kRed));
  EXPECT_TRUE(ColourNear(img, plot.ToPixel(0.1, 2), kGreen));
  EXPECT_TRUE(ColourNear(img, plot.ToPixel(9.9, 2), kGreen));
  // Nothing in the margins: the top one above the frame, the left and right ones beside it.
  EXPECT_EQ(CountColour(img, kRed, cv::Rect(0, 0, img.cols, r.y - 2)), 0);
  EXPECT_EQ(CountColour(img, kGreen, cv::Rect(0, 0, r.x - 2, img.rows)), 0);
  EXPECT_EQ(CountColour(img, kGreen, cv::Rect(r.br().x + 2, 0, img.cols - r.br().x - 2, img.rows)),
            0);
}

TEST(Plot, ABarReachesItsValueOnTheAxis) {
  Plot plot("bars", Small());
  plot.SetCategories({"a", "b"});
  plot.SetYAxis({"ml", 0.0, 10.0, 2.0});
  plot.AddBars("", {4, 7}, kGreen);
  const cv::Mat img = plot.Render();
  for (int i = 0; i < 2; ++i) {
    const double v = i == 0 ? 4 : 7;
    const int x = plot.ToPixel(i, 0).x;
    int top = -1, bottom = -1;
    for (int y = 0; y < img.rows; ++y) {
      if (!Near(img.at<cv::Vec3b>(y, x), kGreen, 0)) continue;
      if (top < 0) top = y;
      bottom = y;
    }
    EXPECT_NEAR(top, plot.ToPixel(i, v).y, 1) << i;
    EXPECT_NEAR(bottom, plot.ToPixel(i, 0).y, 1) << i;
  }
  // Half the slot wide, centred: a quarter slot either side is white.
  const int slot = plot.ToPixel(1, 0).x - plot.ToPixel(0, 0).x;
  EXPECT_TRUE(Near(img.at<cv::Vec3b>(plot.ToPixel(0, 2) + cv::Point(slot / 4 - 2, 0)), kGreen, 0));
  EXPECT_FALSE(Near(img.at<cv::Vec3b>(plot.ToPixel(0, 2) + cv::Point(slot / 4 + 2, 0)), kGreen, 0));
}

TEST(Plot, StackedBarsPutPositivePartsUpFromZeroAndNegativeOnesDown) {
  PlotOptions o = Small();
  o.bars = BarLayout::kStacked;
  Plot plot("stack", o);
  plot.SetCategories({"c"});
  plot.SetYAxis({"ml", -10.0, 10.0, 5.0});
  plot.AddBars("a", {3}, kRed);
  plot.AddBars("b", {-4}, kBlue);
  plot.AddBars("c", {2}, kGreen);
  plot.AddMarks("mean", {1}, kBlack);
  const cv::Mat img = plot.Render();
  auto at = [&](double v) { return img.at<cv::Vec3b>(plot.ToPixel(0, v)); };
  EXPECT_TRUE(Near(at(2.0), kRed, 0));
  EXPECT_TRUE(Near(at(4.0), kGreen, 0));
  EXPECT_TRUE(Near(at(-2.0), kBlue, 0));
  EXPECT_TRUE(Near(at(1.0), kBlack, 60));
  EXPECT_FALSE(Near(at(6.0), kGreen, 40));
  EXPECT_FALSE(Near(at(-6.0), kBlue, 40));
}

TEST(Plot, GroupedBarsStandSideBySide) {
  Plot plot("grouped", Small());
  plot.SetCategories({"only"});
  plot.SetYAxis({"", 0.0, 10.0});
  plot.AddBars("a", {5}, kRed);
  plot.AddBars("b", {5}, kBlue);
  const cv::Mat img = plot.Render();
  const int quarter = (plot.PlotArea().width / 4) / 2;  // half a bar's half
  EXPECT_TRUE(Near(img.at<cv::Vec3b>(plot.ToPixel(0, 2) - cv::Point(quarter, 0)), kRed, 0));
  EXPECT_TRUE(Near(img.at<cv::Vec3b>(plot.ToPixel(0, 2) + cv::Point(quarter, 0)), kBlue, 0));
}

TEST(Plot, ANonFiniteBarIsLeftOutAndItsNeighboursStay) {
  Plot plot("gaps", Small());
  plot.SetCategories({"a", "b", "c"});
  plot.SetYAxis({"", 0.0, 10.0});
  plot.AddBars({5, kNaN, -kInf}, {kRed, kGreen, kBlue});
  const cv::Mat img = plot.Render();
  EXPECT_TRUE(Near(img.at<cv::Vec3b>(plot.ToPixel(0, 2)), kRed, 0));
  EXPECT_EQ(CountColour(img, kGreen, {}, 0), 0);
  EXPECT_EQ(CountColour(img, kBlue, {}, 0), 0);
}

TEST(Plot, TheDiagonalRunsWhereYEqualsX) {
  Plot plot = Numeric();
  plot.AddDiagonal();
  const cv::Mat img = plot.Render();
  const cv::Scalar grey(150, 150, 150);
  EXPECT_TRUE(ColourNear(img, plot.ToPixel(5, 5), grey, 30));
  EXPECT_FALSE(ColourNear(img, plot.ToPixel(5, 7.5), grey, 30));
}

TEST(Plot, TheLegendShowsNamedSeriesOnly) {
  PlotOptions o = Small();
  o.right_px = 120;
  o.legend = LegendPlace::kRight;
  Plot named("legend", o);
  named.SetXAxis({"", 0.0, 1.0});
  named.SetYAxis({"", 0.0, 1.0});
  named.AddLine("named", {0, 1}, {0, 1}, kRed);
  named.AddPoints("", {0.5}, {0.2}, kBlue);
  const cv::Mat img = named.Render();
  const cv::Rect margin(named.PlotArea().br().x + 1, 0, o.right_px - 1, img.rows);
  EXPECT_GT(CountColour(img, kRed, margin), 10);
  EXPECT_EQ(CountColour(img, kBlue, margin), 0);
}

TEST(Plot, WriteStoresTheRenderedImageLosslessly) {
  testing::TempDir dir;
  Plot plot = Numeric();
  plot.AddLine("line", {0, 10}, {0, 10}, kRed);
  plot.Write(dir / "plot.png");
  const cv::Mat back = sensors::ReadImage(dir / "plot.png", cv::IMREAD_COLOR, "plot");
  ASSERT_FALSE(back.empty());
  EXPECT_EQ(cv::norm(back, plot.Render(), cv::NORM_INF), 0.0);
  EXPECT_FALSE(std::filesystem::exists(dir / "plot.png.partial"));
}

TEST(Plot, AnEmptyPlotOrAMissingAxisIsAnError) {
  Plot empty = Numeric();
  EXPECT_THROW_WITH(empty.Render(), InputError, "plot 'test'", "nothing to draw");
  Plot no_y("no y", Small());
  no_y.SetXAxis({"", 0.0, 1.0});
  no_y.AddLine("", {0}, {0}, kRed);
  EXPECT_THROW_WITH(no_y.Render(), InputError, "plot 'no y'", "both axes");
  EXPECT_THROW_WITH(no_y.ToPixel(0, 0), InputError, "plot 'no y'");
}

TEST(Plot, AnUnwritablePathNamesTheFile) {
  testing::TempDir dir;
  Plot plot = Numeric();
  plot.AddDiagonal();
  EXPECT_THROW_WITH(plot.Write(dir / "missing" / "plot.png"), InputError, "plot 'test'",
                    "missing/plot.png");
  EXPECT_THROW_WITH(plot.Write(dir / "plot.txt"), InputError, "plot.txt", ".png");
  EXPECT_FALSE(std::filesystem::exists(dir / "plot.txt"));
}

TEST(Plot, BadArgumentsThrowWithTheirValues) {
  PlotOptions o = Small();
  o.width_px = 50;
  EXPECT_THROW_WITH((void)Plot("x", o), InputError, "width_px", "50", "[100, 8192]");
  o = Small();
  o.left_px = 300;
  EXPECT_THROW_WITH((void)Plot("x", o), InputError, "width_px - left_px - right_px", ">= 20");
  o = Small();
  o.bar_width = 0.0;
  EXPECT_THROW_WITH((void)Plot("x", o), InputError, "bar_width", "(0, 1]");

  Plot plot("bad", Small());
  EXPECT_THROW_WITH(plot.SetXAxis({"", 1.0, 1.0}), InputError, "plot 'bad'", "x axis", "min < max");
  EXPECT_THROW_WITH(plot.SetYAxis({"", 0.0, kNaN}), InputError, "y axis", "nan");
  EXPECT_THROW_WITH(plot.SetYAxis({"", 0.0, 1.0, -1.0}), InputError, "tick_step", ">= 0");
  EXPECT_THROW_WITH(plot.SetYAxis({"", 0.0, 1000.0, 1.0}), InputError, "more than 100 ticks");
  EXPECT_THROW_WITH(plot.SetCategories({}), InputError, "no categories");
  EXPECT_THROW_WITH(plot.AddLine("short", {0, 1}, {0}, kRed), InputError, "series 'short'",
                    "2 x values, 1 y values");
  EXPECT_THROW_WITH(plot.AddPoints("huge", {0}, {0}, kRed, 0), InputError, "series 'huge'",
                    "1 .. 20");
  EXPECT_THROW_WITH(plot.AddBars("early", {1}, kRed), InputError, "SetCategories first");
  plot.SetCategories({"a", "b"});
  EXPECT_THROW_WITH(plot.AddBars("one", {1}, kRed), InputError, "1 values for 2 categories");
  EXPECT_THROW_WITH(plot.AddBars({1, 2}, {kRed, kRed, kRed}), InputError, "3 colours for 2 bars");
  EXPECT_THROW_WITH(plot.AddMarks("m", {1, 2, 3}, kRed), InputError, "3 values for 2 categories");
  EXPECT_THROW_WITH(plot.AddCategoryGroup("g", 1, 2), InputError, "category group 'g'",
                    "2 categories");
}

TEST(NiceTickStep, IsOneTwoOrFiveTimesAPowerOfTen) {
  EXPECT_DOUBLE_EQ(NiceTickStep(1.0), 0.1);
  EXPECT_DOUBLE_EQ(NiceTickStep(300.0), 50.0);
  EXPECT_DOUBLE_EQ(NiceTickStep(7.0), 1.0);
  EXPECT_DOUBLE_EQ(NiceTickStep(100.0), 10.0);
  EXPECT_DOUBLE_EQ(NiceTickStep(15.0), 2.0);
  EXPECT_DOUBLE_EQ(NiceTickStep(0.003, 5), 0.001);
  EXPECT_THROW_WITH(NiceTickStep(0.0), InputError, "span");
  EXPECT_THROW_WITH(NiceTickStep(1.0, 0), InputError, "max_ticks");
}

TEST(PaletteColour, HasSixDistinctColoursAndWrapsRound) {
  for (int a = 0; a < kPaletteSize; ++a)
    for (int b = a + 1; b < kPaletteSize; ++b)
      EXPECT_NE(PaletteColour(a), PaletteColour(b));
  EXPECT_EQ(PaletteColour(kPaletteSize), PaletteColour(0));
  EXPECT_EQ(PaletteColour(-1), PaletteColour(kPaletteSize - 1));
}

// The plots on the helper, end to end: the first curve in the palette's first colour; each RMSE
// bar in its method's colour, and none for a method without a number.
TEST(PlotsOnTheHelper, PrecisionRecallDrawsEachCurveInItsPaletteColour) {
  testing::TempDir dir;
  PrecisionRecall pr;
  pr.Add((cv::Mat_<unsigned char>(2, 3) << 200, 100, 50, 255, 0, 150),
         (cv::Mat_<unsigned char>(2, 3) << 255, 255, 0, 255, 0, 0));
  WritePrecisionRecallPlot(dir / "pr.png", "test", {{"net", &pr}});
  const cv::Mat img = sensors::ReadImage(dir / "pr.png", cv::IMREAD_COLOR, "plot");
  ASSERT_EQ(img.size(), cv::Size(600, 560));
  EXPECT_GT(CountColour(img, PaletteColour(0), {}, 10), 200);
  EXPECT_EQ(CountColour(img, PaletteColour(1), {}, 10), 0);
}

TEST(PlotsOnTheHelper, RmseDrawsABarPerMethodWithANumber) {
  testing::TempDir dir;
  WriteRmsePlot(dir / "rmse.png", "test",
                {{"model-based-thermal", 20.0}, {"mf-det", 30.0}, {"mf-det-rgb", kNaN}});
  const cv::Mat img = sensors::ReadImage(dir / "rmse.png", cv::IMREAD_COLOR, "plot");
  ASSERT_EQ(img.size(), cv::Size(1000, 460));
  EXPECT_GT(CountColour(img, cv::Scalar(40, 120, 230), {}, 0), 1000);  // model-based-thermal
  EXPECT_GT(CountColour(img, cv::Scalar(60, 60, 210), {}, 0), 1000);   // mf-det
  EXPECT_EQ(CountColour(img, cv::Scalar(60, 170, 60), {}, 0), 0);      // mf-det-rgb: no number
}

TEST(PlotsOnTheHelper, VolumeOverTimeDrawsEachSeriesInItsColourAndSurvivesOneFrame) {
  testing::TempDir dir;
  const std::vector<double> t = {0.0, 1.0, 2.0, 3.0};
  WriteVolumePlot(dir / "v.png", "test", t,
                  {{"ground truth", {0.0, 50.0, 100.0, 150.0}, {0, 150, 0}},
                   {"estimate", {0.0, 40.0, kNaN, 160.0}, {200, 0, 0}}});
  const cv::Mat img = sensors::ReadImage(dir / "v.png", cv::IMREAD_COLOR, "plot");
  ASSERT_EQ(img.size(), cv::Size(900, 500));
  EXPECT_GT(CountColour(img, cv::Scalar(0, 150, 0), {}, 0), 300);
  EXPECT_GT(CountColour(img, cv::Scalar(200, 0, 0), {}, 0), 30);  // the legend and 0 to 1 s
  // The frame spans x 70 to 880 px for 0 to 3 s: from 1.05 s on, the estimate's NaN at 2 s
  // leaves nothing of its colour (the legend is at the top left).
  EXPECT_EQ(CountColour(img, cv::Scalar(200, 0, 0), cv::Rect(360, 0, 500, 500), 0), 0);
  // One frame at time 0 still makes a plot rather than dividing by a zero-long axis.
  WriteVolumePlot(dir / "one.png", "test", {0.0}, {{"ground truth", {10.0}, {0, 150, 0}}});
  EXPECT_TRUE(std::filesystem::exists(dir / "one.png"));
}

}  // namespace
}  // namespace decant::eval
