#include "ui/models/fill_curve.h"

#include <algorithm>

namespace decant::ui {

std::vector<FillCurvePoint> SampleFillCurve(const geometry::Cavity& cavity, int samples) {
  samples = std::max(samples, 2);
  std::vector<FillCurvePoint> points;
  points.reserve(samples);
  const double lo = cavity.floor_height_m();
  const double hi = cavity.rim_height_m();
  for (int i = 0; i < samples; ++i) {
    const double h = lo + (hi - lo) * i / (samples - 1);
    points.push_back({h * 1000.0, cavity.VolumeAtHeightMl(h)});
  }
  return points;
}

}  // namespace decant::ui
