#include "decant/estimation/step_interpolator.h"

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <string>

#include "decant/base/error.h"

namespace decant::estimation {

void StepInterpolatorOptions::Validate() const {
  const auto require = [](bool ok, const char* field, double value, const char* expected) {
    if (!ok)
      throw InputError(std::string("step interpolation ") + field + " = " + std::to_string(value) +
                       ": expected " + expected);
  };
  if (flow_crossings < 2 || flow_crossings > 20)
    throw InputError("step interpolation flow_crossings = " + std::to_string(flow_crossings) +
                     ": expected [2, 20]");
  require(cap >= 0.0 && cap <= 1.0, "cap", cap, "[0, 1]");
  require(max_flow_ml_s > 0.0 && std::isfinite(max_flow_ml_s), "max_flow_ml_s", max_flow_ml_s,
          "> 0");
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
  if (has_last_) time_s = std::max(time_s, last_time_s_);
  const double x = estimate.mean_ml;
  if (!has_last_) {
    has_last_ = true;
    last_time_s_ = time_s;
    last_ml_ = x;
    return;
  }
  const double w = bins_.width_ml();
  if (x > last_ml_) {
    // Every inner edge passed since the last estimate, at the time the mean passed it (linearly
    // between the two estimates).
    const int first = static_cast<int>(std::floor((last_ml_ - bins_.min_ml) / w)) + 1;
    for (int k = std::max(first, 1); k < bins_.count; ++k) {
      const double edge = bins_.min_ml + k * w;
      if (edge > x) break;
      Recross(last_time_s_ + (time_s - last_time_s_) * (edge - last_ml_) / (x - last_ml_), edge);
    }
  } else if (x < last_ml_) {
    // Fell back: the crossings above it are undone.
    while (!crossings_.empty() && crossings_.back().second > x)
      crossings_.pop_back();
    Refit();
  }
  last_time_s_ = time_s;
  last_ml_ = x;
}

void StepInterpolator::Recross(double time_s, double edge_ml) {
  crossings_.emplace_back(time_s, edge_ml);
  while (crossings_.size() > static_cast<std::size_t>(options_.flow_crossings))
    crossings_.pop_front();
  Refit();
}

void StepInterpolator::Refit() {
  flow_ml_s_ = 0.0;
  if (crossings_.size() < 2) return;
  // About the mean time, so that crossings at (nearly) the same time give no slope rather than
  // the rounding of two large sums.
  double mean_t = 0.0, mean_v = 0.0;
  for (const auto& [t, v] : crossings_) {
    mean_t += t;
    mean_v += v;
  }
  const double n = static_cast<double>(crossings_.size());
  mean_t /= n;
  mean_v /= n;
  double stt = 0.0, stv = 0.0;
  for (const auto& [t, v] : crossings_) {
    stt += (t - mean_t) * (t - mean_t);
    stv += (t - mean_t) * (v - mean_v);
  }
  constexpr double kMinSpreadS2 = 1e-9;  // s^2: crossings within tens of microseconds
  if (stt <= kMinSpreadS2) return;
  flow_ml_s_ = std::clamp(stv / stt, 0.0, options_.max_flow_ml_s);
}

double StepInterpolator::At(double time_s, double fallback_ml) const {
  if (!has_last_) return fallback_ml;
  if (crossings_.empty() || flow_ml_s_ <= 0.0) return last_ml_;
  const auto& [t, edge] = crossings_.back();
  return edge + std::min(flow_ml_s_ * std::max(time_s - t, 0.0), options_.cap * bins_.width_ml());
}

}  // namespace decant::estimation
