#include "decant/estimation/model_based.h"

#include <cmath>

#include "decant/base/error.h"
#include "decant/raycast/container_view.h"

namespace decant::estimation {

void ObservationTable::Validate() const {
  for (double p : {liquid_given_liquid, liquid_given_not}) {
    if (!(p > 0.0 && p < 1.0))
      throw InputError("observation table: probability " + std::to_string(p) + ": expected (0, 1)");
  }
}

ModelBasedObserver::ModelBasedObserver(const geometry::Container& container,
                                       const Eigen::Isometry3d& X_WR, const sensors::Camera& rgb,
                                       const VolumeBins& bins, const ObservationTable& table)
    : bins_(bins), table_(table), size_(rgb.intrinsics.width, rgb.intrinsics.height) {
  bins.Validate();
  table.Validate();
  const geometry::Cavity& cavity = container.cavity();
  // Each bin's surface height in W: the fill-height table, by bisection once per pose.
  std::vector<double> surface_z(bins.count);
  for (int b = 0; b < bins.count; ++b) {
    const double v = std::clamp(bins.centre_ml(b), 0.0, cavity.capacity_ml());
    surface_z[b] =
        X_WR.translation().z() + (v <= 0.0 ? cavity.floor_height_m() : cavity.HeightForVolumeM(v));
  }
  const std::vector<raycast::Ray> rays = raycast::CameraRays(rgb);
  const raycast::ContainerHits hits = raycast::CastAtContainer(container, X_WR, rays);
  const auto& hs = hits.solid;
  const auto& hc = hits.cavity;
  for (std::size_t i = 0; i < rays.size(); ++i) {
    if (!raycast::LooksInside(rays[i], hs[i], hc[i]) || rays[i].direction.z() >= 0.0f) continue;
    // Liquid is seen where the plane is crossed between entering the cavity and meeting the
    // mesh: surface above the mesh hit, below the entry.
    const double z_hit = rays[i].origin.z() + hs[i].t * rays[i].direction.z();
    const double z_enter = rays[i].origin.z() + hc[i].t * rays[i].direction.z();
    int first = bins.count;
    for (int b = 0; b < bins.count; ++b) {
      if (surface_z[b] >= z_hit && surface_z[b] <= z_enter + 1e-6) {
        first = b;
        break;
      }
    }
    pixel_.push_back(static_cast<int>(i));
    first_bin_.push_back(first);
  }
}

std::vector<double> ModelBasedObserver::LogLikelihood(const cv::Mat& labels) const {
  if (labels.size() != size_) {
    throw InputError("labels are " + std::to_string(labels.cols) + "x" +
                     std::to_string(labels.rows) + "; expected " + std::to_string(size_.width) +
                     "x" + std::to_string(size_.height));
  }
  const bool soft = labels.type() == CV_32FC1;
  if (!soft && labels.type() != CV_8UC1)
    throw InputError("labels: expected 8-bit or float single-channel");
  const double ll_liquid_obs_liquid = std::log(table_.liquid_given_liquid);
  const double ll_not_obs_liquid = std::log(1.0 - table_.liquid_given_liquid);
  const double ll_liquid_obs_not = std::log(table_.liquid_given_not);
  const double ll_not_obs_not = std::log(1.0 - table_.liquid_given_not);
  // L(b) = sum_j N_j + sum over pixels expected liquid at b of (A_j - N_j).
  std::vector<double> delta(bins_.count + 1, 0.0);
  double base = 0.0;
  for (std::size_t j = 0; j < pixel_.size(); ++j) {
    double a, n;  // log P(observation | expected liquid), log P(observation | expected not)
    if (soft) {
      const float p = labels.at<float>(pixel_[j]);
      if (!std::isfinite(p)) continue;
      const double q = std::clamp(static_cast<double>(p), 0.0, 1.0);
      a = std::log(q * table_.liquid_given_liquid + (1.0 - q) * (1.0 - table_.liquid_given_liquid));
      n = std::log(q * table_.liquid_given_not + (1.0 - q) * (1.0 - table_.liquid_given_not));
    } else if (labels.at<uchar>(pixel_[j]) != 0) {
      a = ll_liquid_obs_liquid;
      n = ll_liquid_obs_not;
    } else {
      a = ll_not_obs_liquid;
      n = ll_not_obs_not;
    }
    base += n;
    delta[first_bin_[j]] += a - n;
  }
  std::vector<double> ll(bins_.count);
  double acc = 0.0;
  for (int b = 0; b < bins_.count; ++b) {
    acc += delta[b];
    ll[b] = base + acc;
  }
  return ll;
}

cv::Mat ModelBasedObserver::ExpectedMask(int bin) const {
  cv::Mat mask(size_, CV_8UC1, cv::Scalar(0));
  for (std::size_t j = 0; j < pixel_.size(); ++j) {
    if (first_bin_[j] <= bin) mask.at<uchar>(pixel_[j]) = 255;
  }
  return mask;
}

}  // namespace decant::estimation
