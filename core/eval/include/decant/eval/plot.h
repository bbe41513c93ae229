// The PNG plots Decant writes (a pour bench's scatter and error budget, a detector's
// precision-recall curves, an estimator's volume over time, the RMSE per method) drawn one way:
// one layout of margins, axes, grid, tick labels, legend and palette, in OpenCV.
//
// Data coordinates are the axes' units, y up; pixels are OpenCV's (origin top left, y down).
// A categorical x axis puts category i at x = i. A non-finite value is a gap: a line breaks
// there, a point, bar or mark is left out; nothing is drawn at a corner for it. Lines are clipped
// at the frame, bars end at it, points outside the axes' ranges are left out (clamp them first to
// show them at the edge).
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include <opencv2/core/mat.hpp>
#include <opencv2/core/types.hpp>

namespace decant::eval {

// The palette, BGR as OpenCV takes it: blue, orange, green, red, purple, grey, then round again.
// Series that stand for different things take colours k = 0, 1, 2, ... in order.
cv::Scalar PaletteColour(int k);
inline constexpr int kPaletteSize = 6;

// 1, 2 or 5 times a power of ten: the smallest such step that cuts `span` (> 0) into at most
// `max_ticks` (>= 1) intervals.
double NiceTickStep(double span, int max_ticks = 10);

struct Axis {
  std::string label;  // "time (s)"; drawn under the x axis, upwards beside the y axis
  double min = 0.0;   // finite, < max
  double max = 1.0;
  double tick_step = 0.0;  // > 0 in the axis' units, 100 ticks at most; 0: NiceTickStep
  int tick_decimals = -1;  // [0, 6]; -1: as many as the step needs
};

enum class LegendPlace { kNone, kTopLeft, kBottomLeft, kRight };  // inside, inside, right margin
enum class BarLayout { kGrouped, kStacked };  // stacked: positive parts up from 0, negative down
enum class CategoryLabels { kHorizontal, kUpward };

struct PlotOptions {
  int width_px = 640;  // [100, 8192], as height_px
  int height_px = 480;
  // Margins around the frame, >= 0, leaving a frame of at least 20 x 20 px. The title sits in the
  // top one, the x label in the bottom one, tick labels and the y label in the left one.
  int left_px = 70;
  int right_px = 20;
  int top_px = 50;
  int bottom_px = 60;
  LegendPlace legend = LegendPlace::kTopLeft;
  BarLayout bars = BarLayout::kGrouped;
  double bar_width = 0.5;       // (0, 1]: the fraction of a category's slot its bars take
  int bar_value_decimals = -1;  // [0, 6]: each bar's value written above it; -1: none
  CategoryLabels category_labels = CategoryLabels::kHorizontal;

  // Throws InputError naming the field, its value and the range.
  void Validate() const;
};

// One figure: build it up, then Render or Write. Copyable and movable; it holds only the data.
class Plot {
 public:
  // Throws InputError for options that fail Validate.
  explicit Plot(std::string title, const PlotOptions& options = {});
  Plot(const Plot&) = default;
  Plot& operator=(const Plot&) = default;
  Plot(Plot&&) = default;
  Plot& operator=(Plot&&) = default;

  // A numeric x axis, or categories at x = 0 .. n-1 (which set the x range to [-0.5, n - 0.5]).
  // Throw InputError for a range that is not finite min < max, or no categories.
  void SetXAxis(const Axis& axis);
  void SetCategories(std::vector<std::string> names, const std::string& label = "");
  void SetYAxis(const Axis& axis);
  // A heading over categories first .. first + count - 1 and a divider before them: panels of a
  // bar chart ("model-based" | "model-free"). Throws InputError outside SetCategories' range.
  void AddCategoryGroup(const std::string& label, int first, int count);

  // A series with an empty name has no legend entry. x and y must be of one length (InputError
  // naming the series otherwise).
  void AddLine(const std::string& name, std::vector<double> x, std::vector<double> y,
               const cv::Scalar& colour, int thickness_px = 2);
  void AddPoints(const std::string& name, std::vector<double> x, std::vector<double> y,
                 const cv::Scalar& colour, int radius_px = 5);
  // y = x over the frame, grey, under the data: where a perfect pour lands.
  void AddDiagonal();
  // One bar per category (after SetCategories; one value per category), in one colour with a
  // legend entry, or in one colour per bar without one. Several calls group or stack (options).
  void AddBars(const std::string& name, std::vector<double> values, const cv::Scalar& colour);
  void AddBars(std::vector<double> values, std::vector<cv::Scalar> colours);
  // A short thick stroke across each category's bars at its value: a mean over the parts.
  void AddMarks(const std::string& name, std::vector<double> values, const cv::Scalar& colour);

  // Where data point (x, y) lands; the frame is PlotArea(). Valid after both axes are set.
  cv::Point ToPixel(double x, double y) const;
  cv::Rect PlotArea() const;

  // CV_8UC3 on white. Throws InputError when an axis is missing or nothing was added.
  cv::Mat Render() const;
  // Render, written atomically in the format the extension names (sensors::WriteImage); throws
  // InputError naming the file when it cannot be written.
  void Write(const std::filesystem::path& png) const;

 private:
  enum class Kind { kLine, kPoints, kBars, kMarks };
  struct Series {
    Kind kind;
    std::string name;
    std::vector<double> x, y;
    std::vector<cv::Scalar> colours;  // one, or one per bar
    int size_px = 0;
  };
  struct Group {
    std::string label;
    int first = 0, count = 0;
  };

  std::string Where() const;
  void Check(const Series& s) const;
  double PixelX(double x) const;
  double PixelY(double y) const;
  void DrawAxes(cv::Mat& img) const;
  void DrawBars(cv::Mat& img) const;
  void DrawCategoryLabels(cv::Mat& img) const;
  void DrawLegend(cv::Mat& img) const;

  std::string title_;
  PlotOptions options_;
  Axis x_, y_;
  bool has_x_ = false, has_y_ = false, diagonal_ = false;
  std::vector<std::string> categories_;
  std::vector<Group> groups_;
  std::vector<Series> series_;
};

}  // namespace decant::eval
