#include "decant/calibration/coverage.h"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "decant/base/error.h"

namespace decant::calibration {

namespace {

double Cross(const cv::Point2d& a, const cv::Point2d& b) {
  return a.x * b.y - a.y * b.x;
}

// The angle at b of the path a-b-c, radians.
double AngleAt(const cv::Point2d& a, const cv::Point2d& b, const cv::Point2d& c) {
  const cv::Point2d u = a - b, v = c - b;
  return std::acos(std::clamp(u.dot(v) / (std::hypot(u.x, u.y) * std::hypot(v.x, v.y)), -1.0, 1.0));
}

}  // namespace

ViewParameters ParametersOf(const std::vector<cv::Point2f>& corners, const BoardSpec& board,
                            cv::Size image_size) {
  if (static_cast<int>(corners.size()) != board.cols * board.rows) {
    throw InputError("coverage: " + std::to_string(corners.size()) + " corners for a " +
                     std::to_string(board.cols) + "x" + std::to_string(board.rows) + " board");
  }
  if (image_size.area() <= 0) throw InputError("coverage: empty image size");
  // The four outermost inner corners, in order around the board.
  const cv::Point2d a = corners.front();
  const cv::Point2d b = corners[board.cols - 1];
  const cv::Point2d c = corners.back();
  const cv::Point2d d = corners[corners.size() - board.cols];
  // Quadrilateral area from its two triangles.
  const double area = 0.5 * std::abs(Cross(b - a, c - a)) + 0.5 * std::abs(Cross(c - a, d - a));
  const double side = std::sqrt(area);
  cv::Point2d mean(0.0, 0.0);
  for (const auto& p : corners)
    mean += cv::Point2d(p);
  mean *= 1.0 / corners.size();
  const double w = image_size.width, h = image_size.height;
  ViewParameters v;
  v.x = std::clamp((mean.x - side / 2.0) / std::max(1.0, w - side), 0.0, 1.0);
  v.y = std::clamp((mean.y - side / 2.0) / std::max(1.0, h - side), 0.0, 1.0);
  v.size = std::sqrt(area / (w * h));
  v.skew = std::clamp(2.0 * std::abs(std::numbers::pi / 2.0 - AngleAt(a, b, c)), 0.0, 1.0);
  return v;
}

Coverage CoverageOf(const std::vector<ViewParameters>& views) {
  Coverage c;
  c.views = static_cast<int>(views.size());
  if (views.empty()) return c;
  auto spread = [&views](double ViewParameters::*m) {
    const auto [lo, hi] = std::minmax_element(
        views.begin(), views.end(),
        [m](const ViewParameters& p, const ViewParameters& q) { return p.*m < q.*m; });
    return (*hi).*m - (*lo).*m;
  };
  const std::array<double, 4> s{spread(&ViewParameters::x), spread(&ViewParameters::y),
                                spread(&ViewParameters::size), spread(&ViewParameters::skew)};
  for (int i = 0; i < 4; ++i)
    c.progress[i] = std::min(1.0, s[i] / Coverage::kGoodSpread[i]);
  return c;
}

}  // namespace decant::calibration
