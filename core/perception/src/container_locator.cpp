#include "decant/perception/container_locator.h"

#include <string>
#include <vector>

#include <flann/config.h>
#include <pcl/pcl_config.h>  // the version's macros alone: PCL itself is the plugin's (locator_pcl.cpp)

#include "decant/base/error.h"
#include "decant/raycast/container_view.h"
#include "decant/raycast/scene.h"
#include "decant/sensors/regions.h"

namespace decant::perception {
namespace {

void Require(bool ok, const char* field, double value, const char* condition) {
  if (!ok)
    throw InputError(std::string("locator: ") + field + " = " + std::to_string(value) +
                     ": expected " + condition);
}

}  // namespace

void LocatorOptions::Validate() const {
  Require(voxel_m > 0.0 && voxel_m <= 0.05, "voxel_m", voxel_m, "(0, 0.05]");
  Require(plane_distance_m > 0.0 && plane_distance_m <= 0.05, "plane_distance_m", plane_distance_m,
          "(0, 0.05]");
  Require(min_plane_fraction > 0.0 && min_plane_fraction <= 1.0, "min_plane_fraction",
          min_plane_fraction, "(0, 1]");
  Require(max_range_m > 0.0, "max_range_m", max_range_m, "> 0");
  Require(cluster_tolerance_m > 0.0 && cluster_tolerance_m <= 0.1, "cluster_tolerance_m",
          cluster_tolerance_m, "(0, 0.1]");
  Require(min_cluster_points >= 3, "min_cluster_points", min_cluster_points, ">= 3");
  Require(standing_m > 0.0, "standing_m", standing_m, "> 0");
  Require(yaw_candidates >= 1 && yaw_candidates <= 72, "yaw_candidates", yaw_candidates, "1..72");
  Require(max_fit_rmse_m > 0.0, "max_fit_rmse_m", max_fit_rmse_m, "> 0");
  Require(up_hint_C.norm() > 0.0 && up_hint_C.allFinite(), "|up_hint_C|", up_hint_C.norm(), "> 0");
  Require(max_table_tilt_deg > 0.0 && max_table_tilt_deg <= 90.0, "max_table_tilt_deg",
          max_table_tilt_deg, "(0, 90]");
}

std::string LocatorLibraries() {
  return std::string("PCL ") + PCL_VERSION_PRETTY + ", FLANN " + FLANN_VERSION_;
}

const char* ToString(LocateStatus s) {
  switch (s) {
    case LocateStatus::kOk:
      return "ok";
    case LocateStatus::kNoPlane:
      return "no_plane";
    case LocateStatus::kNoCluster:
      return "no_cluster";
    case LocateStatus::kPoorFit:
      return "poor_fit";
  }
  return "unknown";
}

cv::Mat LabelRegions(const geometry::Container& container, const Eigen::Isometry3d& X_WR,
                     const sensors::Camera& rgb) {
  const std::vector<raycast::Ray> rays = raycast::CameraRays(rgb);
  const raycast::ContainerHits hits = raycast::CastAtContainer(container, X_WR, rays);
  cv::Mat regions(rgb.intrinsics.height, rgb.intrinsics.width, CV_8UC1, cv::Scalar(0));
  for (std::size_t i = 0; i < rays.size(); ++i) {
    if (!hits.solid[i].hit()) continue;
    regions.at<uchar>(static_cast<int>(i)) =
        raycast::LooksInside(rays[i], hits.solid[i], hits.cavity[i]) ? sensors::kRegionInner
                                                                     : sensors::kRegionOuter;
  }
  return regions;
}

}  // namespace decant::perception
