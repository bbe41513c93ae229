// A least-squares line of y on x through (x, y) pairs, computed about the means so that points
// with large, close x (times in seconds, say) do not lose the slope to rounding.
#pragma once

#include <cstddef>

namespace decant {

struct LineFit {
  std::size_t n = 0;
  double mean_x = 0.0, mean_y = 0.0;
  double sxx = 0.0;  // sum of (x - mean_x)^2
  double sxy = 0.0;  // sum of (x - mean_x)(y - mean_y)

  // Any range of pairs whose elements bind as [x, y].
  template <class Pairs>
  static LineFit Of(const Pairs& xy) {
    LineFit f;
    for (const auto& [x, y] : xy) {
      f.mean_x += x;
      f.mean_y += y;
      ++f.n;
    }
    if (f.n == 0) return f;
    f.mean_x /= static_cast<double>(f.n);
    f.mean_y /= static_cast<double>(f.n);
    for (const auto& [x, y] : xy) {
      f.sxx += (x - f.mean_x) * (x - f.mean_x);
      f.sxy += (x - f.mean_x) * (y - f.mean_y);
    }
    return f;
  }
  // Meaningful only when sxx is well above 0: the caller says how far.
  double slope() const { return sxy / sxx; }
};

}  // namespace decant
