#include "decant/estimation/step_interpolator.h"

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <string>

#include "decant/base/error.h"
#include "decant/base/line_fit.h"

namespace decant::estimation {

void StepInterpolatorOptions::Validate() const {
  const auto require = [](bool ok, const char* field, const std::string& value,
                          const char* expected) {
    if (!ok)
      throw InputError(std::string("step interpolation ") + field + " = " + value + ": expected " +
                       expected);
  };
  require(flow_crossings >= 2 && flow_crossings <= 20, "flow_crossings",
          std::to_string(flow_crossings), "[2, 20]");
  require(cap >= 0.0 && cap <= 1.0, "cap", std::to_string(cap), "[0, 1]");
  require(max_flow_ml_s > 0.0 && std::isfinite(max_flow_ml_s), "max_flow_ml_s",
          std::to_string(max_flow_ml_s), "> 0");
}

StepInterpolator::StepInterpolator(VolumeBins bins, StepInterpolatorOptions options)
    : bins_(bins), options_(options) {
  bins_.Validate();
  options_.Validate();
}

void StepInterpolator::Observe(double time_s, const Estimate& estimate) {
  if (!estimate.valid || estimate.skipped || !std::isfinite(estimate.mean_ml) ||
      !std::isfinite(time_s))
    return;
  const double x = estimate.mean_ml;
  if (has_last_) {
    time_s = std::max(time_s, last_time_s_);
    if (x > last_ml_)
      Cross(time_s, x);
    else if (x < last_ml_)
      FallBack(x);
  }
  has_last_ = true;
  last_time_s_ = time_s;
  last_ml_ = x;
}

void StepInterpolator::Cross(double time_s, double x) {
  // Every inner edge passed since the last estimate, at the time the mean passed it (linearly
  // between the two estimates).
  const double w = bins_.width_ml();
  const int first = static_cast<int>(std::floor((last_ml_ - bins_.min_ml) / w)) + 1;
  for (int k = std::max(first, 1); k < bins_.count; ++k) {
    const double edge = bins_.min_ml + k * w;
    if (edge > x) break;
    crossings_.emplace_back(
        last_time_s_ + (time_s - last_time_s_) * (edge - last_ml_) / (x - last_ml_), edge);
  }
  while (crossings_.size() > static_cast<std::size_t>(options_.flow_crossings))
    crossings_.pop_front();
  Refit();
}

void StepInterpolator::FallBack(double x) {
  while (!crossings_.empty() && crossings_.back().second > x)
    crossings_.pop_back();
  Refit();
}

void StepInterpolator::Refit() {
  flow_ml_s_ = 0.0;
  if (crossings_.size() < 2) return;
  const LineFit line = LineFit::Of(crossings_);
  constexpr double kMinSpreadS2 = 1e-9;  // s^2: crossings within tens of microseconds
  if (line.sxx <= kMinSpreadS2) return;
  flow_ml_s_ = std::clamp(line.slope(), 0.0, options_.max_flow_ml_s);
}

double StepInterpolator::At(double time_s, double fallback_ml) const {
  if (!has_last_) return fallback_ml;
  if (crossings_.empty() || flow_ml_s_ <= 0.0) return last_ml_;
  const auto& [t, edge] = crossings_.back();
  return edge + std::min(flow_ml_s_ * std::max(time_s - t, 0.0), options_.cap * bins_.width_ml());
}

}  // namespace decant::estimation
