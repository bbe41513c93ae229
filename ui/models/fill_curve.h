// The fill curve of an upright container, sampled for plotting: volume against height.
// Pure logic, tested without widgets.
#pragma once

#include <vector>

#include "decant/geometry/cavity.h"

namespace decant::ui {

struct FillCurvePoint {
  double height_mm;  // above the container's lowest point
  double volume_ml;
};

// `samples` >= 2 heights evenly spaced from the cavity's floor to its rim.
std::vector<FillCurvePoint> SampleFillCurve(const geometry::Cavity& cavity, int samples);

}  // namespace decant::ui
