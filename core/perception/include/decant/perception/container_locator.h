// Finding the target container on the table from one depth image, as the paper does with PCL:
// back-project to a point cloud, downsample, find the table plane (RANSAC), cluster what stands
// on it (Euclidean clustering), pick the cluster the container explains best, and fit the
// container's pose with ICP against points sampled from its mesh where the camera would see it,
// started upright on the plane at the cluster with a coarse yaw search (a mug's handle breaks
// its symmetry). Then every RGB pixel is labelled inner (it sees the inside of the container, so
// could see liquid there), outer, or neither, by ray casting the posed mesh and cavity.
//
// Frames: depth and RGB cameras are given with their poses X_WC; the fit itself needs only the
// camera frame (the table plane gives "up"), and the result is reported in both.
#pragma once

#include <string>
#include <utility>
#include <vector>

#include <Eigen/Geometry>
#include <opencv2/core/mat.hpp>

#include "decant/geometry/container.h"
#include "decant/sensors/camera.h"

namespace decant::perception {

struct LocatorOptions {
  double voxel_m = 0.004;              // downsampling; (0, 0.05]
  double plane_distance_m = 0.008;     // RANSAC inlier band of the table; (0, 0.05]
  double min_plane_fraction = 0.2;     // of the points, for the plane to be the table; (0, 1]
  double max_range_m = 2.5;            // depth beyond this is ignored; > 0
  double cluster_tolerance_m = 0.012;  // Euclidean clustering; (0, 0.1]
  int min_cluster_points = 60;
  double standing_m = 0.025;      // a cluster stands on the table if it reaches this close
  int yaw_candidates = 12;        // coarse search; [1, 72]
  double max_fit_rmse_m = 0.006;  // worse is refused as a poor fit; > 0
  // The table is a plane whose normal is within max_table_tilt_deg of this direction, in the depth
  // camera's frame: by default the image's up (-Y), which holds for a camera that is not rolled
  // far; a wall facing the camera is not a table. Unit-free (normalised here).
  Eigen::Vector3d up_hint_C = -Eigen::Vector3d::UnitY();
  double max_table_tilt_deg = 70.0;  // (0, 90]

  void Validate() const;
};

// Raised whenever LocateContainer's result for the same depth image, cameras and mesh changes (its
// steps, or LocatorOptions' defaults, which offline commands locate with): offline results are
// cached under it (eval::LocatedCachePath), and another version locates again.
inline constexpr int kLocatorVersion = 1;
// The libraries the locator's answer also depends on, as built here ("PCL 1.13.0, FLANN 1.9.2"),
// for the same cache's key: another build of them locates again.
std::string LocatorLibraries();

enum class LocateStatus { kOk, kNoPlane, kNoCluster, kPoorFit };
const char* ToString(LocateStatus status);

struct LocateResult {
  LocateStatus status = LocateStatus::kNoPlane;
  std::string message;                                     // why not, or a summary
  Eigen::Isometry3d X_CR = Eigen::Isometry3d::Identity();  // container in the depth camera
  Eigen::Isometry3d X_WR = Eigen::Isometry3d::Identity();  // container in the world
  double yaw_rad = 0.0;                                    // about the table normal, in W
  bool yaw_ambiguous = false;  // another yaw fits as well (a symmetric view: the handle hidden)
  double fit_rmse_m = 0.0;     // ICP residual over the cluster
  int cloud_points = 0;        // after downsampling
  int plane_points = 0;
  int cluster_points = 0;
  Eigen::Vector4d plane_C = Eigen::Vector4d::Zero();  // n.x + d = 0 in C, n toward the camera
  double seconds = 0.0;
  std::vector<std::pair<std::string, double>> stage_seconds;  // where the time went (when kOk)
  cv::Mat regions;  // CV_8UC1 in RGB pixels: 255 inner, 128 outer, 0 neither (when kOk)

  bool ok() const { return status == LocateStatus::kOk; }
};

// Expected outcomes (no plane, no cluster, poor fit) are results, not exceptions. Throws
// InputError for a depth image of the wrong type or size.
LocateResult LocateContainer(const cv::Mat& depth_mm, const sensors::Camera& depth_camera,
                             const geometry::Container& container,
                             const sensors::Camera& rgb_camera, const LocatorOptions& options = {});

// The target without its mesh, for estimators that need only where it is (the model-free
// networks' crop): the table, then the largest cluster standing on it. X_WR is its centroid on
// the table (axes the table's, yaw 0), `regions` the RGB pixels that see it, all 128 (outer: the
// inside cannot be told without a model); fit_rmse_m is 0. Fails as LocateContainer does (no
// plane, no standing cluster).
LocateResult LocateWithoutMesh(const cv::Mat& depth_mm, const sensors::Camera& depth_camera,
                               const sensors::Camera& rgb_camera,
                               const LocatorOptions& options = {});

// The region labels (as LocateResult::regions) for a container posed at X_WR.
cv::Mat LabelRegions(const geometry::Container& container, const Eigen::Isometry3d& X_WR,
                     const sensors::Camera& rgb);

}  // namespace decant::perception
