#include "decant/estimation/model_free.h"

#include <algorithm>
#include <cmath>
#include <string>

#include "decant/base/error.h"

namespace decant::estimation {

ModelFreeObserver::ModelFreeObserver(const std::vector<std::vector<double>>& confusion,
                                     double max_ml, const VolumeBins& bins, Form form,
                                     double self_weight, double floor)
    : bins_(bins), form_(form) {
  bins.Validate();
  if (!(max_ml > 0.0) || !std::isfinite(max_ml))
    throw InputError("model-free observation: max_ml must be positive");
  if (!(self_weight >= 0.0) || !(floor >= 0.0 && floor < 1.0))
    throw InputError("model-free observation: self_weight >= 0 and floor in [0, 1) expected");
  classes_ = static_cast<int>(confusion.size());
  if (classes_ == 0) throw InputError("model-free observation: the confusion has no classes");
  for (const auto& row : confusion) {
    if (static_cast<int>(row.size()) != classes_)
      throw InputError("model-free observation: the confusion must be square (" +
                       std::to_string(classes_) + " classes)");
    for (double v : row)
      if (!std::isfinite(v) || v < 0.0)
        throw InputError(
            "model-free observation: the confusion holds a negative or non-finite "
            "count");
  }
  const double width = max_ml / classes_;
  // Counts by network class and volume bin, each class given `self_weight` of its own bin.
  const int n_bins = bins.count;
  p_.assign(static_cast<std::size_t>(classes_) * n_bins, 0.0);
  auto at = [&](int k, int b) -> double& { return p_[static_cast<std::size_t>(k) * n_bins + b]; };
  for (int k = 0; k < classes_; ++k) {
    for (int j = 0; j < classes_; ++j)
      at(k, bins.BinOf((j + 0.5) * width)) += confusion[k][j];
    at(k, bins.BinOf((k + 0.5) * width)) += self_weight;
  }
  if (form == Form::kPaper) {
    for (int k = 0; k < classes_; ++k) {
      double total = 0.0;
      for (int b = 0; b < n_bins; ++b)
        total += at(k, b);
      for (int b = 0; b < n_bins; ++b) {
        const double p = total > 0.0 ? at(k, b) / total : (b == bins.BinOf((k + 0.5) * width));
        at(k, b) = (1.0 - floor) * p + floor / n_bins;
      }
    }
    return;
  }
  for (int b = 0; b < n_bins; ++b) {
    double total = 0.0;
    for (int k = 0; k < classes_; ++k)
      total += at(k, b);
    for (int k = 0; k < classes_; ++k) {
      // A bin no class reaches (bins finer than the classes): the classes whose centre is in it,
      // or failing that the nearest.
      const double p =
          total > 0.0 ? at(k, b) / total
                      : (std::min(classes_ - 1, static_cast<int>(bins.centre_ml(b) / width)) == k);
      at(k, b) = (1.0 - floor) * p + floor / classes_;
    }
  }
}

std::vector<double> ModelFreeObserver::LogLikelihood(
    const std::vector<double>& class_probability) const {
  std::vector<double> out(bins_.count, NAN);
  if (static_cast<int>(class_probability.size()) != classes_) return out;
  for (double p : class_probability)
    if (!std::isfinite(p)) return out;
  std::fill(out.begin(), out.end(), 0.0);
  for (int k = 0; k < classes_; ++k) {
    const double pk = class_probability[k];
    if (pk <= 0.0) continue;
    const double* row = &p_[static_cast<std::size_t>(k) * bins_.count];
    for (int b = 0; b < bins_.count; ++b)
      out[b] += pk * row[b];
  }
  for (double& v : out)
    v = std::log(std::max(v, 1e-300));
  return out;
}

}  // namespace decant::estimation
