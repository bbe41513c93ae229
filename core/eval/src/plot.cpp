#include "decant/eval/plot.h"

#include <algorithm>
#include <cmath>
#include <utility>

#include <opencv2/imgproc.hpp>

#include "decant/base/error.h"
#include "decant/base/number_format.h"
#include "png.h"

namespace decant::eval {
namespace {

const cv::Scalar kWhite(255, 255, 255);
const cv::Scalar kText(0, 0, 0);
const cv::Scalar kTickText(60, 60, 60);
const cv::Scalar kGrid(230, 230, 230);
const cv::Scalar kZero(90, 90, 90);
const cv::Scalar kFrame(120, 120, 120);
const cv::Scalar kReference(150, 150, 150);
const cv::Scalar kLegendBorder(180, 180, 180);
constexpr int kFont = cv::FONT_HERSHEY_SIMPLEX;
constexpr double kTickScale = 0.45;
constexpr double kLabelScale = 0.5;
constexpr int kLegendRow = 20;
constexpr int kLegendSample = 30;

void Require(bool ok, const char* field, double value, const char* condition) {
  if (!ok)
    throw InputError(std::string("PlotOptions.") + field + " = " + Shortest(value) + ": expected " +
                     condition);
}

cv::Size TextSize(const std::string& text, double scale) {
  int baseline = 0;
  return cv::getTextSize(text, kFont, scale, 1, &baseline);
}

void Text(cv::Mat& img, const std::string& text, cv::Point at, double scale,
          const cv::Scalar& colour = kText) {
  cv::putText(img, text, at, kFont, scale, colour, 1, cv::LINE_AA);
}

// `text` turned to read upwards, its left end at the bottom; `length` px along the text at most.
cv::Mat UpwardText(const std::string& text, double scale, int length) {
  cv::Mat flat(20, std::max(1, std::min(length, TextSize(text, scale).width + 4)), CV_8UC3, kWhite);
  Text(flat, text, {2, 14}, scale);
  cv::Mat turned;
  cv::rotate(flat, turned, cv::ROTATE_90_COUNTERCLOCKWISE);
  return turned;
}

// Copies `patch` into `img` at `at`, cut at the image's edges.
void Paste(cv::Mat& img, const cv::Mat& patch, cv::Point at) {
  const cv::Rect want(at, patch.size());
  const cv::Rect inside = want & cv::Rect(0, 0, img.cols, img.rows);
  if (inside.empty()) return;
  patch(cv::Rect(inside.tl() - at, inside.size())).copyTo(img(inside));
}

int TickDecimals(const Axis& axis, double step) {
  if (axis.tick_decimals >= 0) return axis.tick_decimals;
  int d = 0;
  while (d < 6 && std::abs(step * std::pow(10.0, d) - std::round(step * std::pow(10.0, d))) > 1e-6)
    ++d;
  return d;
}

double TickStep(const Axis& axis) {
  return axis.tick_step > 0.0 ? axis.tick_step : NiceTickStep(axis.max - axis.min);
}

// The ticks of `axis` that fall inside it, multiples of its step.
std::vector<double> Ticks(const Axis& axis) {
  const double step = TickStep(axis);
  const double slack = 1e-9 * (axis.max - axis.min);
  std::vector<double> ticks;
  for (double k = std::ceil((axis.min - slack) / step); k * step <= axis.max + slack; k += 1.0)
    ticks.push_back(std::abs(k) < 0.5 ? 0.0 : k * step);  // never "-0"
  return ticks;
}

void CheckAxis(const std::string& where, const char* name, const Axis& axis) {
  if (!(std::isfinite(axis.min) && std::isfinite(axis.max) && axis.min < axis.max))
    throw InputError(where + ": " + name + " axis [" + Fixed(axis.min, 3) + ", " +
                     Fixed(axis.max, 3) + "]: expected finite min < max");
  if (!(axis.tick_step >= 0.0 && std::isfinite(axis.tick_step)))
    throw InputError(where + ": " + name + " axis tick_step " + Fixed(axis.tick_step, 3) +
                     ": expected >= 0 (0 picks one)");
  if ((axis.max - axis.min) / TickStep(axis) > 100.0)
    throw InputError(where + ": " + name + " axis tick_step " + Fixed(axis.tick_step, 6) +
                     " over [" + Fixed(axis.min, 3) + ", " + Fixed(axis.max, 3) +
                     "]: more than 100 ticks");
  if (axis.tick_decimals < -1 || axis.tick_decimals > 6)
    throw InputError(where + ": " + name + " axis tick_decimals " +
                     std::to_string(axis.tick_decimals) + ": expected -1 .. 6");
}

// Cohen-Sutherland in double pixels: the part of p0-p1 inside `r` (its pixel centres), or false.
// In double, so that a value far off the axes (1e300 ml) cannot overflow an int on the way; an
// end is moved onto an edge by interpolating from the other end, which keeps a segment from a
// point in range to one far outside exact where it crosses the frame.
bool ClipSegment(cv::Point2d& p0, cv::Point2d& p1, const cv::Rect& r) {
  const double x0 = r.x, x1 = r.x + r.width - 1, y0 = r.y, y1 = r.y + r.height - 1;
  enum { kLeft = 1, kRight = 2, kTop = 4, kBottom = 8 };
  auto code = [&](const cv::Point2d& p) {
    return (p.x < x0 ? kLeft : p.x > x1 ? kRight : 0) | (p.y < y0 ? kTop : p.y > y1 ? kBottom : 0);
  };
  for (int moves = 0; moves < 8; ++moves) {
    const int c0 = code(p0), c1 = code(p1);
    if ((c0 | c1) == 0) return true;
    if ((c0 & c1) != 0) return false;
    cv::Point2d& p = c0 != 0 ? p0 : p1;
    const cv::Point2d q = c0 != 0 ? p1 : p0;
    const int c = c0 != 0 ? c0 : c1;
    // q is on the inner side of the edge p is beyond, so the denominators are not zero.
    if (c & (kLeft | kRight)) {
      const double edge = c & kLeft ? x0 : x1;
      p = {edge, q.y + (p.y - q.y) * ((edge - q.x) / (p.x - q.x))};
    } else {
      const double edge = c & kTop ? y0 : y1;
      p = {q.x + (p.x - q.x) * ((edge - q.y) / (p.y - q.y)), edge};
    }
  }
  return code(p0) == 0 && code(p1) == 0;
}

cv::Point Round(const cv::Point2d& p) {
  return {static_cast<int>(std::lround(p.x)), static_cast<int>(std::lround(p.y))};
}

}  // namespace

cv::Scalar PaletteColour(int k) {
  static const cv::Scalar kPalette[kPaletteSize] = {{200, 90, 30}, {20, 140, 230}, {40, 160, 40},
                                                    {40, 40, 210}, {160, 40, 160}, {120, 120, 120}};
  return kPalette[((k % kPaletteSize) + kPaletteSize) % kPaletteSize];
}

double NiceTickStep(double span, int max_ticks) {
  if (!(span > 0.0 && std::isfinite(span)) || max_ticks < 1)
    throw InputError("NiceTickStep: span " + Fixed(span, 6) + ", max_ticks " +
                     std::to_string(max_ticks) + ": expected a finite span > 0 and max_ticks >= 1");
  const double raw = span / max_ticks;
  const double power = std::pow(10.0, std::floor(std::log10(raw)));
  for (double m : {1.0, 2.0, 5.0, 10.0})
    if (m * power >= raw * (1.0 - 1e-9)) return m * power;
  return 10.0 * power;
}

void PlotOptions::Validate() const {
  Require(width_px >= 100 && width_px <= 8192, "width_px", width_px, "[100, 8192]");
  Require(height_px >= 100 && height_px <= 8192, "height_px", height_px, "[100, 8192]");
  Require(left_px >= 0, "left_px", left_px, ">= 0");
  Require(right_px >= 0, "right_px", right_px, ">= 0");
  Require(top_px >= 0, "top_px", top_px, ">= 0");
  Require(bottom_px >= 0, "bottom_px", bottom_px, ">= 0");
  Require(width_px - left_px - right_px >= 20, "width_px - left_px - right_px",
          width_px - left_px - right_px, ">= 20");
  Require(height_px - top_px - bottom_px >= 20, "height_px - top_px - bottom_px",
          height_px - top_px - bottom_px, ">= 20");
  Require(bar_width > 0.0 && bar_width <= 1.0, "bar_width", bar_width, "(0, 1]");
  Require(bar_value_decimals >= -1 && bar_value_decimals <= 6, "bar_value_decimals",
          bar_value_decimals, "-1 .. 6");
}

Plot::Plot(std::string title, const PlotOptions& options)
    : title_(std::move(title)), options_(options) {
  options_.Validate();
}

std::string Plot::Where() const {
  return "plot '" + title_ + "'";
}

void Plot::SetXAxis(const Axis& axis) {
  CheckAxis(Where(), "x", axis);
  x_ = axis;
  has_x_ = true;
  categories_.clear();
  groups_.clear();
}

void Plot::SetCategories(std::vector<std::string> names, const std::string& label) {
  if (names.empty()) throw InputError(Where() + ": no categories for the x axis");
  const double n = static_cast<double>(names.size());
  x_ = Axis{label, -0.5, n - 0.5, 1.0, 0};
  has_x_ = true;
  categories_ = std::move(names);
  groups_.clear();
}

void Plot::SetYAxis(const Axis& axis) {
  CheckAxis(Where(), "y", axis);
  y_ = axis;
  has_y_ = true;
}

void Plot::AddCategoryGroup(const std::string& label, int first, int count) {
  const int n = static_cast<int>(categories_.size());
  if (first < 0 || count < 1 || first + count > n)
    throw InputError(Where() + ": category group '" + label + "' " + std::to_string(first) + " + " +
                     std::to_string(count) + ": expected within the " + std::to_string(n) +
                     " categories");
  groups_.push_back({label, first, count});
}

void Plot::Check(const Series& s) const {
  const std::string what = Where() + ": series '" + s.name + "'";
  if (s.kind == Kind::kLine || s.kind == Kind::kPoints) {
    if (s.x.size() != s.y.size())
      throw InputError(what + ": " + std::to_string(s.x.size()) + " x values, " +
                       std::to_string(s.y.size()) + " y values; expected as many");
    if (s.size_px < 1 || s.size_px > 20)
      throw InputError(what + ": size " + std::to_string(s.size_px) + " px; expected 1 .. 20");
    return;
  }
  if (categories_.empty()) throw InputError(what + ": bars and marks need SetCategories first");
  if (s.y.size() != categories_.size())
    throw InputError(what + ": " + std::to_string(s.y.size()) + " values for " +
                     std::to_string(categories_.size()) + " categories; expected one each");
  if (s.colours.size() != 1 && s.colours.size() != s.y.size())
    throw InputError(what + ": " + std::to_string(s.colours.size()) + " colours for " +
                     std::to_string(s.y.size()) + " bars; expected 1 or one each");
}

void Plot::AddLine(const std::string& name, std::vector<double> x, std::vector<double> y,
                   const cv::Scalar& colour, int thickness_px) {
  Series s{Kind::kLine, name, std::move(x), std::move(y), {colour}, thickness_px};
  Check(s);
  series_.push_back(std::move(s));
}

void Plot::AddPoints(const std::string& name, std::vector<double> x, std::vector<double> y,
                     const cv::Scalar& colour, int radius_px) {
  Series s{Kind::kPoints, name, std::move(x), std::move(y), {colour}, radius_px};
  Check(s);
  series_.push_back(std::move(s));
}

void Plot::AddDiagonal() {
  diagonal_ = true;
}

void Plot::AddBars(const std::string& name, std::vector<double> values, const cv::Scalar& colour) {
  Series s{Kind::kBars, name, {}, std::move(values), {colour}, 0};
  Check(s);
  series_.push_back(std::move(s));
}

void Plot::AddBars(std::vector<double> values, std::vector<cv::Scalar> colours) {
  Series s{Kind::kBars, "", {}, std::move(values), std::move(colours), 0};
  Check(s);
  series_.push_back(std::move(s));
}

void Plot::AddMarks(const std::string& name, std::vector<double> values, const cv::Scalar& colour) {
  Series s{Kind::kMarks, name, {}, std::move(values), {colour}, 2};
  Check(s);
  series_.push_back(std::move(s));
}

cv::Rect Plot::PlotArea() const {
  return {options_.left_px, options_.top_px,
          options_.width_px - options_.left_px - options_.right_px,
          options_.height_px - options_.top_px - options_.bottom_px};
}

double Plot::PixelX(double x) const {
  const cv::Rect r = PlotArea();
  return r.x + (x - x_.min) / (x_.max - x_.min) * (r.width - 1);
}

double Plot::PixelY(double y) const {
  const cv::Rect r = PlotArea();
  return r.y + (y_.max - y) / (y_.max - y_.min) * (r.height - 1);
}

cv::Point Plot::ToPixel(double x, double y) const {
  if (!has_x_ || !has_y_) throw InputError(Where() + ": ToPixel before both axes are set");
  // Far off the axes, a point still has a pixel: clamped well outside any image.
  const double px = std::clamp(PixelX(x), -1e6, 1e6), py = std::clamp(PixelY(y), -1e6, 1e6);
  return Round({px, py});
}

void Plot::DrawAxes(cv::Mat& img) const {
  const cv::Rect r = PlotArea();
  const int right = r.x + r.width - 1, bottom = r.y + r.height - 1;
  const double y_step = TickStep(y_);
  for (double v : Ticks(y_)) {
    const int y = ToPixel(x_.min, v).y;
    cv::line(img, {r.x, y}, {right, y}, kGrid, 1);
    const std::string label = Fixed(v, TickDecimals(y_, y_step));
    Text(img, label, {r.x - 6 - TextSize(label, kTickScale).width, y + 5}, kTickScale, kTickText);
  }
  if (categories_.empty()) {
    const double x_step = TickStep(x_);
    for (double v : Ticks(x_)) {
      const int x = ToPixel(v, y_.min).x;
      cv::line(img, {x, r.y}, {x, bottom}, kGrid, 1);
      const std::string label = Fixed(v, TickDecimals(x_, x_step));
      Text(img, label, {x - TextSize(label, kTickScale).width / 2, bottom + 20}, kTickScale,
           kTickText);
    }
  }
  if (y_.min < 0.0 && y_.max > 0.0) {
    const int y = ToPixel(x_.min, 0.0).y;
    cv::line(img, {r.x, y}, {right, y}, kZero, 1);
  }
  for (const Group& g : groups_) {
    const double x0 = PixelX(g.first - 0.5), x1 = PixelX(g.first + g.count - 0.5);
    if (g.first > 0) {
      const int x = static_cast<int>(std::lround(x0));
      cv::line(img, {x, r.y}, {x, bottom}, kFrame, 2);
    }
    const int width = TextSize(g.label, kLabelScale).width;
    Text(img, g.label, {static_cast<int>(std::lround((x0 + x1) / 2)) - width / 2, r.y - 8},
         kLabelScale);
  }
}

void Plot::DrawBars(cv::Mat& img) const {
  const cv::Rect r = PlotArea();
  std::vector<const Series*> bars;
  for (const Series& s : series_)
    if (s.kind == Kind::kBars) bars.push_back(&s);
  const double slot = PixelX(1.0) - PixelX(0.0);
  const double width = options_.bar_width * slot;
  const bool stacked = options_.bars == BarLayout::kStacked;
  const double each = stacked || bars.empty() ? width : width / static_cast<double>(bars.size());
  const double base = std::clamp(0.0, y_.min, y_.max);
  const int n = static_cast<int>(categories_.size());
  std::vector<double> up(n, 0.0), down(n, 0.0);
  const double top = r.y, bottom = r.y + r.height - 1;
  auto row = [&](double v) {
    return static_cast<int>(std::lround(std::clamp(PixelY(v), top, bottom)));
  };
  for (std::size_t j = 0; j < bars.size(); ++j) {
    const Series& s = *bars[j];
    for (int i = 0; i < n; ++i) {
      const double v = s.y[i];
      if (!std::isfinite(v)) continue;
      const double left = PixelX(i) - width / 2 + (stacked ? 0.0 : each * static_cast<double>(j));
      const int x0 = static_cast<int>(std::lround(left));
      const int x1 = std::max(x0, static_cast<int>(std::lround(left + each)) - 1);
      double from = base, to = v;
      if (stacked) {
        double& at = v > 0 ? up[i] : down[i];
        from = at;
        to = at + v;
        at = to;
      }
      const cv::Scalar& colour = s.colours.size() == 1 ? s.colours[0] : s.colours[i];
      cv::rectangle(img, cv::Point(x0, row(from)), cv::Point(x1, row(to)), colour, cv::FILLED);
      if (options_.bar_value_decimals >= 0) {
        const std::string label = Fixed(v, options_.bar_value_decimals);
        const int w = TextSize(label, 0.42).width;
        const int y = to >= from ? row(to) - 5 : row(to) + 15;
        Text(img, label, {(x0 + x1) / 2 - w / 2, y}, 0.42);
      }
    }
  }
  for (const Series& s : series_) {
    if (s.kind != Kind::kMarks) continue;
    for (int i = 0; i < n; ++i) {
      if (!std::isfinite(s.y[i]) || s.y[i] < y_.min || s.y[i] > y_.max) continue;
      const int y = ToPixel(i, s.y[i]).y;
      const int x0 = static_cast<int>(std::lround(PixelX(i) - width / 2)) - 8;
      const int x1 = static_cast<int>(std::lround(PixelX(i) + width / 2)) + 8;
      cv::line(img, {x0, y}, {x1, y}, s.colours[0], s.size_px, cv::LINE_AA);
    }
  }
}

void Plot::DrawCategoryLabels(cv::Mat& img) const {
  const cv::Rect r = PlotArea();
  const int bottom = r.y + r.height - 1;
  const double slot = PixelX(1.0) - PixelX(0.0);
  for (int i = 0; i < static_cast<int>(categories_.size()); ++i) {
    const std::string& name = categories_[i];
    const int centre = static_cast<int>(std::lround(PixelX(i)));
    if (options_.category_labels == CategoryLabels::kUpward) {
      const cv::Mat turned = UpwardText(name, 0.4, std::max(1, options_.bottom_px - 10));
      Paste(img, turned, {centre - turned.cols / 2, bottom + 5});
      continue;
    }
    // As large as its slot allows; names still too long alternate between two rows.
    const int text = std::max(TextSize(name, kTickScale).width, 1);
    const double scale = std::clamp(kTickScale * (slot - 6) / text, 0.36, kTickScale);
    const int width = TextSize(name, scale).width;
    const bool second_row = width > slot - 6 && i % 2 == 1;
    Text(img, name, {centre - width / 2, bottom + 22 + (second_row ? 16 : 0)}, scale);
  }
}

void Plot::DrawLegend(cv::Mat& img) const {
  std::vector<const Series*> entries;
  int text_width = 0;
  for (const Series& s : series_) {
    if (s.name.empty()) continue;
    entries.push_back(&s);
    text_width = std::max(text_width, TextSize(s.name, kTickScale).width);
  }
  if (entries.empty() || options_.legend == LegendPlace::kNone) return;
  const cv::Rect r = PlotArea();
  const cv::Size box(8 + kLegendSample + 6 + text_width + 8,
                     8 + kLegendRow * static_cast<int>(entries.size()));
  cv::Point at(r.x + 10, r.y + 10);
  if (options_.legend == LegendPlace::kBottomLeft) at.y = r.y + r.height - 10 - box.height;
  if (options_.legend == LegendPlace::kRight) at.x = r.x + r.width + 10;
  cv::rectangle(img, cv::Rect(at, box), kWhite, cv::FILLED);
  cv::rectangle(img, cv::Rect(at, box), kLegendBorder, 1);
  for (std::size_t k = 0; k < entries.size(); ++k) {
    const Series& s = *entries[k];
    const int y = at.y + 4 + kLegendRow * static_cast<int>(k) + kLegendRow / 2;
    const cv::Point mid(at.x + 8 + kLegendSample / 2, y);
    const cv::Scalar& colour = s.colours[0];
    switch (s.kind) {
      case Kind::kLine:
        cv::line(img, mid - cv::Point(kLegendSample / 2, 0), mid + cv::Point(kLegendSample / 2, 0),
                 colour, s.size_px, cv::LINE_AA);
        break;
      case Kind::kPoints:
        cv::circle(img, mid, std::min(s.size_px, 6), colour, cv::FILLED, cv::LINE_AA);
        break;
      case Kind::kBars:
        cv::rectangle(img, mid - cv::Point(6, 6), mid + cv::Point(6, 6), colour, cv::FILLED);
        break;
      case Kind::kMarks:
        cv::line(img, mid - cv::Point(9, 0), mid + cv::Point(9, 0), colour, s.size_px, cv::LINE_AA);
        break;
    }
    Text(img, s.name, {at.x + 8 + kLegendSample + 6, y + 5}, kTickScale);
  }
}

cv::Mat Plot::Render() const {
  if (!has_x_ || !has_y_) throw InputError(Where() + ": set both axes before drawing");
  if (series_.empty() && !diagonal_)
    throw InputError(Where() + ": nothing to draw (no lines, points, bars or marks)");
  const cv::Rect r = PlotArea();
  cv::Mat img(options_.height_px, options_.width_px, CV_8UC3, kWhite);
  DrawAxes(img);
  if (diagonal_) {
    const double lo = std::max(x_.min, y_.min), hi = std::min(x_.max, y_.max);
    if (lo < hi) cv::line(img, ToPixel(lo, lo), ToPixel(hi, hi), kReference, 1, cv::LINE_AA);
  }
  if (!categories_.empty()) DrawBars(img);
  for (const Series& s : series_) {
    if (s.kind == Kind::kLine) {
      for (std::size_t i = 1; i < s.x.size(); ++i) {
        cv::Point2d a(PixelX(s.x[i - 1]), PixelY(s.y[i - 1])), b(PixelX(s.x[i]), PixelY(s.y[i]));
        if (!std::isfinite(a.x) || !std::isfinite(a.y) || !std::isfinite(b.x) ||
            !std::isfinite(b.y) || !ClipSegment(a, b, r))
          continue;
        cv::line(img, Round(a), Round(b), s.colours[0], s.size_px, cv::LINE_AA);
      }
    } else if (s.kind == Kind::kPoints) {
      const double slack_x = 1e-9 * (x_.max - x_.min), slack_y = 1e-9 * (y_.max - y_.min);
      for (std::size_t i = 0; i < s.x.size(); ++i) {
        const double x = s.x[i], y = s.y[i];
        // NaN fails every comparison, so this leaves it out too.
        if (!(x >= x_.min - slack_x && x <= x_.max + slack_x && y >= y_.min - slack_y &&
              y <= y_.max + slack_y))
          continue;
        cv::circle(img, ToPixel(x, y), s.size_px, s.colours[0], cv::FILLED, cv::LINE_AA);
      }
    }
  }
  cv::rectangle(img, r, kFrame, 1);
  if (!categories_.empty()) DrawCategoryLabels(img);
  if (!x_.label.empty()) {
    const int width = TextSize(x_.label, kLabelScale).width;
    Text(img, x_.label, {r.x + r.width / 2 - width / 2, options_.height_px - 15}, kLabelScale);
  }
  if (!y_.label.empty()) {
    const cv::Mat turned = UpwardText(y_.label, kLabelScale, r.height);
    Paste(img, turned, {4, r.y + r.height / 2 - turned.rows / 2});
  }
  if (!title_.empty()) {
    // As large as the image allows, centred over the frame where it fits.
    const double scale = std::clamp(
        0.6 * (options_.width_px - 10) / std::max(TextSize(title_, 0.6).width, 1), 0.35, 0.6);
    const int width = TextSize(title_, scale).width;
    const int x =
        std::clamp(r.x + r.width / 2 - width / 2, 5, std::max(5, options_.width_px - 5 - width));
    Text(img, title_, {x, options_.top_px >= 40 ? 22 : std::max(14, options_.top_px - 8)}, scale);
  }
  DrawLegend(img);
  return img;
}

void Plot::Write(const std::filesystem::path& png) const {
  const cv::Mat img = Render();
  try {
    WritePng(png, img);
  } catch (const InputError& e) {
    throw InputError(Where() + ": " + e.what());
  }
}

}  // namespace decant::eval
