#include "ui/models/volume_series.h"

#include <algorithm>
#include <cmath>

#include "decant/base/error.h"
#include "decant/dataset/derived_files.h"
#include "decant/dataset/sequence.h"

namespace decant::ui {

double VolumeSeries::max_ml() const {
  double m = 50.0;
  auto grow = [&m](const std::vector<double>& v) {
    for (double x : v) {
      if (std::isfinite(x)) m = std::max(m, x);
    }
  };
  grow(truth_ml);
  grow(groundtruth_ml);
  for (const auto& [name, v] : estimates_ml)
    grow(v);
  for (const auto& [t, v] : scale_ml)
    m = std::max(m, v);
  return m;
}

VolumeSeries LoadVolumeSeries(const std::filesystem::path& dir) {
  const dataset::SequenceReader reader(dir);
  VolumeSeries s;
  for (const auto& r : reader.records()) {
    s.time_s.push_back(r.time_s);
    if (r.truth) s.truth_ml.push_back(r.truth->target_ml);
    if (r.scale_ml) s.scale_ml.emplace_back(r.time_s, *r.scale_ml);
  }
  // What a sequence may have, or not yet, or have broken: a file that does not read is left out
  // of the plot, not an error that hides the rest.
  try {
    if (std::filesystem::exists(dataset::GroundTruthPath(dir))) {
      const auto gt = dataset::ReadGroundTruthVolumes(dir);
      if (gt.size() == s.time_s.size()) s.groundtruth_ml = gt;
    }
  } catch (const InputError&) {
  }
  for (const std::string& name : dataset::EstimateNames(dir)) {
    try {
      std::vector<double> ml = dataset::ReadEstimatedVolumes(dataset::EstimatesPath(dir, name));
      if (ml.size() == s.time_s.size()) s.estimates_ml[name] = std::move(ml);
    } catch (const InputError&) {
    }
  }
  return s;
}

}  // namespace decant::ui
