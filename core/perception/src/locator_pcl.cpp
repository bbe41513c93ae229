// libdecant_locator_pcl.so: the container locator's PCL code behind the border of
// locator_plugin.h. A program loads it the first time it locates a container.
#include "locator_plugin.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <limits>
#include <memory>
#include <vector>

#include <pcl/filters/voxel_grid.h>
#include <pcl/point_cloud.h>
#include <pcl/point_types.h>
#include <pcl/registration/icp.h>
#include <pcl/registration/transformation_estimation_2D.h>
#include <pcl/sample_consensus/method_types.h>
#include <pcl/sample_consensus/model_types.h>
#include <pcl/search/kdtree.h>
#include <pcl/segmentation/extract_clusters.h>
#include <pcl/segmentation/sac_segmentation.h>

#include <opencv2/imgproc.hpp>

#include "decant/base/error.h"
#include "decant/raycast/container_view.h"
#include "decant/raycast/scene.h"
#include "decant/sensors/regions.h"
#include "serial_kdtree.h"

namespace decant::perception {
namespace {

using Cloud = pcl::PointCloud<pcl::PointXYZ>;

// Points of the container, posed at X_CR, that the camera at the origin of C would see: one ray
// per `stride` pixels over the container's image box.
Cloud::Ptr VisibleModelPoints(const raycast::Scene& model_in_R, const Eigen::Isometry3d& X_CR,
                              const geometry::TriangleMesh& solid,
                              const sensors::CameraIntrinsics& k, int stride) {
  // The camera's rays expressed in R, so that the scene is built once.
  const Eigen::Isometry3d X_RC = X_CR.inverse();
  double u0 = 1e9, v0 = 1e9, u1 = -1e9, v1 = -1e9;
  const Eigen::AlignedBox3d box = solid.Bounds();
  for (int c = 0; c < 8; ++c) {
    const Eigen::Vector3d p = X_CR * box.corner(static_cast<Eigen::AlignedBox3d::CornerType>(c));
    if (p.z() <= 0.01) return Cloud::Ptr(new Cloud);
    u0 = std::min(u0, k.fx * p.x() / p.z() + k.cx);
    u1 = std::max(u1, k.fx * p.x() / p.z() + k.cx);
    v0 = std::min(v0, k.fy * p.y() / p.z() + k.cy);
    v1 = std::max(v1, k.fy * p.y() / p.z() + k.cy);
  }
  std::vector<raycast::Ray> rays;
  const Eigen::Vector3f origin = X_RC.translation().cast<float>();
  for (double v = std::max(0.0, v0); v <= std::min<double>(k.height - 1, v1); v += stride) {
    for (double u = std::max(0.0, u0); u <= std::min<double>(k.width - 1, u1); u += stride) {
      raycast::Ray r;
      r.origin = origin;
      r.direction =
          (X_RC.linear() * Eigen::Vector3d((u - k.cx) / k.fx, (v - k.cy) / k.fy, 1.0).normalized())
              .cast<float>();
      rays.push_back(r);
    }
  }
  std::vector<raycast::Hit> hits(rays.size());
  model_in_R.CastBatch(rays, hits);
  Cloud::Ptr cloud(new Cloud);
  for (std::size_t i = 0; i < rays.size(); ++i) {
    if (!hits[i].hit()) continue;
    const Eigen::Vector3d p_C =
        X_CR * (rays[i].origin + hits[i].t * rays[i].direction).cast<double>();
    cloud->push_back(pcl::PointXYZ(float(p_C.x()), float(p_C.y()), float(p_C.z())));
  }
  return cloud;
}

Cloud::Ptr Transformed(const Cloud& in, const Eigen::Isometry3d& X) {
  Cloud::Ptr out(new Cloud);
  out->reserve(in.size());
  for (const auto& p : in) {
    const Eigen::Vector3d q = X * Eigen::Vector3d(p.x, p.y, p.z);
    out->push_back(pcl::PointXYZ(float(q.x()), float(q.y()), float(q.z())));
  }
  return out;
}

// The RGB pixels that see the target's cluster: every depth pixel above the table within the
// clustering tolerance of one of its points, carried into the RGB camera, the gaps closed.
// 128 ("outer") where the container is; a mesh-free locate cannot tell its inside.
cv::Mat ClusterRegions(const cv::Mat& depth_mm, const sensors::Camera& depth_camera,
                       const sensors::Camera& rgb_camera, const Cloud::Ptr& cluster_C,
                       const Eigen::Vector4d& plane, const LocatorOptions& o) {
  const auto& k = depth_camera.intrinsics;
  const auto& kr = rgb_camera.intrinsics;
  SerialKdTree tree;
  tree.setInputCloud(cluster_C);
  const Eigen::Isometry3d X_RgbD = rgb_camera.X_WC.inverse() * depth_camera.X_WC;
  cv::Mat mask(kr.height, kr.width, CV_8UC1, cv::Scalar(0));
  std::vector<int> idx(1);
  std::vector<float> d2(1);
  const float reach2 = float(o.cluster_tolerance_m * o.cluster_tolerance_m);
  for (int v = 0; v < k.height; ++v) {
    const auto* row = depth_mm.ptr<std::uint16_t>(v);
    for (int u = 0; u < k.width; ++u) {
      const double z = row[u] * 0.001;
      if (z <= 0.0 || z > o.max_range_m) continue;
      const Eigen::Vector3d p((u - k.cx) / k.fx * z, (v - k.cy) / k.fy * z, z);
      if (plane.head<3>().dot(p) + plane[3] <= o.plane_distance_m * 1.5) continue;
      const pcl::PointXYZ q(float(p.x()), float(p.y()), float(p.z()));
      if (tree.nearestKSearch(q, 1, idx, d2) < 1 || d2[0] > reach2) continue;
      const Eigen::Vector3d r = X_RgbD * p;
      if (r.z() <= 0.0) continue;
      const int x = static_cast<int>(std::lround(kr.fx * r.x() / r.z() + kr.cx));
      const int y = static_cast<int>(std::lround(kr.fy * r.y() / r.z() + kr.cy));
      if (x >= 0 && y >= 0 && x < kr.width && y < kr.height) mask.at<std::uint8_t>(y, x) = 128;
    }
  }
  cv::morphologyEx(mask, mask, cv::MORPH_CLOSE,
                   cv::getStructuringElement(cv::MORPH_ELLIPSE, cv::Size(5, 5)));
  return mask;
}

LocateResult Locate(const cv::Mat& depth_mm, const sensors::Camera& depth_camera,
                    const geometry::Container* mesh, const sensors::Camera& rgb_camera,
                    const LocatorOptions& o) {
  o.Validate();
  const auto start = std::chrono::steady_clock::now();
  const auto& k = depth_camera.intrinsics;
  if (depth_mm.empty() || depth_mm.type() != CV_16UC1)
    throw InputError("locate: depth image must be 16-bit millimetres");
  if (depth_mm.cols != k.width || depth_mm.rows != k.height) {
    throw InputError("locate: depth image is " + std::to_string(depth_mm.cols) + "x" +
                     std::to_string(depth_mm.rows) + "; the depth camera is " +
                     std::to_string(k.width) + "x" + std::to_string(k.height));
  }
  LocateResult result;
  auto finish = [&](LocateStatus status, std::string message) {
    result.status = status;
    result.message = std::move(message);
    result.seconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    return result;
  };

  // 1. Back-project and downsample.
  Cloud::Ptr full(new Cloud);
  full->reserve(static_cast<std::size_t>(k.width) * k.height / 2);
  for (int v = 0; v < k.height; ++v) {
    const auto* row = depth_mm.ptr<std::uint16_t>(v);
    for (int u = 0; u < k.width; ++u) {
      const double z = row[u] * 0.001;
      if (z <= 0.0 || z > o.max_range_m) continue;
      full->push_back(
          pcl::PointXYZ(float((u - k.cx) / k.fx * z), float((v - k.cy) / k.fy * z), float(z)));
    }
  }
  Cloud::Ptr cloud(new Cloud);
  pcl::VoxelGrid<pcl::PointXYZ> grid;
  grid.setInputCloud(full);
  grid.setLeafSize(float(o.voxel_m), float(o.voxel_m), float(o.voxel_m));
  grid.filter(*cloud);
  result.cloud_points = static_cast<int>(cloud->size());
  if (cloud->size() < 100)
    return finish(LocateStatus::kNoPlane, "the depth image has almost no valid points");

  const double t_cloud =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  // 2. The table: the largest plane that faces up (a wall facing the camera is not a table).
  pcl::SACSegmentation<pcl::PointXYZ> seg;
  seg.setModelType(pcl::SACMODEL_PLANE);
  seg.setMethodType(pcl::SAC_RANSAC);
  seg.setDistanceThreshold(o.plane_distance_m);
  seg.setMaxIterations(500);
  const Eigen::Vector3d up = o.up_hint_C.normalized();
  Cloud::Ptr remaining(new Cloud(*cloud));
  Eigen::Vector4d plane = Eigen::Vector4d::Zero();
  std::string planes_seen;
  for (int attempt = 0; attempt < 4 && remaining->size() >= 100; ++attempt) {
    seg.setInputCloud(remaining);
    pcl::ModelCoefficients coefficients;
    pcl::PointIndices inliers;
    seg.segment(inliers, coefficients);
    if (coefficients.values.size() != 4 ||
        inliers.indices.size() < o.min_plane_fraction * static_cast<double>(cloud->size())) {
      break;
    }
    Eigen::Vector4d candidate(coefficients.values[0], coefficients.values[1],
                              coefficients.values[2], coefficients.values[3]);
    candidate /= candidate.head<3>().norm();
    if (candidate[3] < 0.0) candidate = -candidate;  // the camera (origin) on the positive side
    const double tilt_deg =
        std::acos(std::clamp(candidate.head<3>().dot(up), -1.0, 1.0)) * 180.0 / M_PI;
    if (tilt_deg <= o.max_table_tilt_deg) {
      plane = candidate;
      result.plane_points = static_cast<int>(inliers.indices.size());
      break;
    }
    char seen[120];
    std::snprintf(seen, sizeof seen, " a plane of %zu points %.0f deg from up (a wall?);",
                  inliers.indices.size(), tilt_deg);
    planes_seen += seen;
    Cloud::Ptr rest(new Cloud);
    std::vector<char> is_inlier(remaining->size(), 0);
    for (int i : inliers.indices)
      is_inlier[i] = 1;
    for (std::size_t i = 0; i < remaining->size(); ++i) {
      if (!is_inlier[i]) rest->push_back((*remaining)[i]);
    }
    remaining = rest;
  }
  if (result.plane_points == 0) {
    return finish(LocateStatus::kNoPlane,
                  "no table plane: no plane of at least " +
                      std::to_string(int(o.min_plane_fraction * 100)) + "% of the " +
                      std::to_string(cloud->size()) + " points faces up;" + planes_seen +
                      " is the table visible to the depth camera (glossy or black tops return "
                      "no depth)?");
  }
  result.plane_C = plane;
  const Eigen::Vector3d n = plane.head<3>();

  // 3. What stands on it.
  Cloud::Ptr above(new Cloud);
  for (const auto& p : *cloud) {
    const double h = n.dot(Eigen::Vector3d(p.x, p.y, p.z)) + plane[3];
    if (h > o.plane_distance_m * 1.5 && h < 0.5) above->push_back(p);
  }
  std::vector<pcl::PointIndices> clusters;
  if (above->size() >= static_cast<std::size_t>(o.min_cluster_points)) {
    pcl::search::KdTree<pcl::PointXYZ>::Ptr tree(new pcl::search::KdTree<pcl::PointXYZ>);
    tree->setInputCloud(above);
    pcl::EuclideanClusterExtraction<pcl::PointXYZ> ec;
    ec.setClusterTolerance(o.cluster_tolerance_m);
    ec.setMinClusterSize(o.min_cluster_points);
    ec.setMaxClusterSize(1000000);
    ec.setSearchMethod(tree);
    ec.setInputCloud(above);
    ec.extract(clusters);
  }
  // The table frame T: z along the plane normal, origin where the camera's axis meets the table.
  const Eigen::Vector3d forward = (Eigen::Vector3d::UnitZ() - n * n.z()).normalized();
  Eigen::Isometry3d X_CT = Eigen::Isometry3d::Identity();
  X_CT.linear().col(2) = n;
  X_CT.linear().col(0) = forward;
  X_CT.linear().col(1) = n.cross(forward);
  X_CT.translation() = -plane[3] * n;  // foot of the camera on the plane
  const Eigen::Isometry3d X_TC = X_CT.inverse();

  // With a mesh, the cluster most like it in height and width; without, the largest standing.
  const double height = mesh ? mesh->solid().Bounds().sizes().z() : 0.0;
  const double width = mesh ? mesh->solid().Bounds().sizes().head<2>().maxCoeff() : 0.0;
  int best_cluster = -1;
  double best_score = std::numeric_limits<double>::infinity();
  std::string rejected;
  for (std::size_t c = 0; c < clusters.size(); ++c) {
    double lo = 1e9, hi = -1e9;
    Eigen::Vector2d mn(1e9, 1e9), mx(-1e9, -1e9);
    for (int i : clusters[c].indices) {
      const Eigen::Vector3d p = X_TC * Eigen::Vector3d((*above)[i].x, (*above)[i].y, (*above)[i].z);
      lo = std::min(lo, p.z());
      hi = std::max(hi, p.z());
      mn = mn.cwiseMin(p.head<2>());
      mx = mx.cwiseMax(p.head<2>());
    }
    if (lo > o.standing_m) {
      rejected += " a cluster floats " + std::to_string(int(lo * 1000)) + " mm above the table;";
      continue;
    }
    const double extent = (mx - mn).maxCoeff();
    // How unlike the container it is: height and width, relative (without a mesh, smaller is
    // less like: minus its share of the points above the table).
    const double score = mesh ? std::abs(hi - height) / height + std::abs(extent - width) / width
                              : -static_cast<double>(clusters[c].indices.size()) /
                                    static_cast<double>(above->size());
    if (score < best_score) {
      best_score = score;
      best_cluster = static_cast<int>(c);
    }
  }
  if (best_cluster < 0 || best_score > 1.2) {
    return finish(LocateStatus::kNoCluster,
                  "no cluster like the container stands on the table (" +
                      std::to_string(clusters.size()) + " cluster(s) above it;" + rejected +
                      (best_cluster >= 0 ? " the nearest in size differs too much" : "") + ")");
  }
  Cloud::Ptr target_T(new Cloud);
  for (int i : clusters[best_cluster].indices) {
    const Eigen::Vector3d p = X_TC * Eigen::Vector3d((*above)[i].x, (*above)[i].y, (*above)[i].z);
    target_T->push_back(pcl::PointXYZ(float(p.x()), float(p.y()), float(p.z())));
  }
  result.cluster_points = static_cast<int>(target_T->size());
  Eigen::Vector2d centroid = Eigen::Vector2d::Zero();
  for (const auto& p : *target_T)
    centroid += Eigen::Vector2d(p.x, p.y);
  centroid /= static_cast<double>(target_T->size());
  if (!mesh) {
    // Where it stands (its points' centroid on the table, the table's axes) and what the RGB
    // camera sees of it: all a model-free estimator's crop needs.
    Cloud::Ptr cluster_C(new Cloud);
    for (int i : clusters[best_cluster].indices)
      cluster_C->push_back((*above)[i]);
    Eigen::Isometry3d X_TR = Eigen::Isometry3d::Identity();
    X_TR.translation() = Eigen::Vector3d(centroid.x(), centroid.y(), 0.0);
    result.X_CR = X_CT * X_TR;
    result.X_WR = depth_camera.X_WC * result.X_CR;
    result.regions = ClusterRegions(depth_mm, depth_camera, rgb_camera, cluster_C, plane, o);
    const double t_regions =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    result.stage_seconds = {{"cloud", t_cloud},
                            {"plane_clusters_and_regions", t_regions - t_cloud}};
    char msg[200];
    std::snprintf(msg, sizeof msg,
                  "found without a mesh: the largest cluster standing on the table, %d points, "
                  "%d RGB pixels",
                  result.cluster_points, cv::countNonZero(result.regions));
    return finish(LocateStatus::kOk, msg);
  }
  const geometry::Container& container = *mesh;
  // The visible points lie on the near side: start the container's axis behind them.
  const Eigen::Vector2d away = (centroid - (X_TC * Eigen::Vector3d::Zero()).head<2>()).normalized();

  const double t_cluster =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  // 4. ICP over yaw and translation in the table plane, from a coarse set of yaws.
  raycast::Scene model;
  model.AddMesh(container.solid());
  model.Commit();
  pcl::IterativeClosestPoint<pcl::PointXYZ, pcl::PointXYZ> icp;
  icp.setTransformationEstimation(
      pcl::registration::TransformationEstimation2D<pcl::PointXYZ, pcl::PointXYZ>::Ptr(
          new pcl::registration::TransformationEstimation2D<pcl::PointXYZ, pcl::PointXYZ>));
  // One tree over the cluster for every ICP round (PCL would rebuild it for each) and the fits.
  const auto cluster_tree = std::make_shared<SerialKdTree>();
  cluster_tree->setInputCloud(target_T);
  icp.setSearchMethodTarget(cluster_tree, /*force_no_recompute=*/true);
  icp.setInputTarget(target_T);
  icp.setMaximumIterations(25);
  icp.setTransformationEpsilon(1e-8);
  icp.setEuclideanFitnessEpsilon(1e-9);
  auto X_TR_of = [](double x, double y, double yaw) {
    Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
    X.linear() = Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix();
    X.translation() = Eigen::Vector3d(x, y, 0.0);
    return X;
  };
  // One ICP round from a pose: visible model points (every `stride` pixels), aligned in the
  // table plane. Returns the fitness (mean squared distance of matched points).
  auto refine = [&](Eigen::Isometry3d* X_TR, int stride, double max_distance, int iterations) {
    Cloud::Ptr source_C = VisibleModelPoints(model, X_CT * *X_TR, container.solid(), k, stride);
    if (source_C->size() < 10) return std::numeric_limits<double>::infinity();
    icp.setInputSource(Transformed(*source_C, X_TC));
    icp.setMaxCorrespondenceDistance(max_distance);
    icp.setMaximumIterations(iterations);
    Cloud aligned;
    icp.align(aligned);
    Eigen::Isometry3d delta;
    delta.matrix() = icp.getFinalTransformation().cast<double>();
    // Keep it on the plane and upright: only yaw and x, y of the step.
    const double yaw = std::atan2(delta.linear()(1, 0), delta.linear()(0, 0));
    *X_TR = X_TR_of(delta.translation().x(), delta.translation().y(), yaw) * *X_TR;
    return icp.getFitnessScore(0.02);
  };
  // How well a pose explains the view, both ways: every observed point near the model's visible
  // surface, and every visible model point near an observation (a handle where the data has
  // none counts against, as does data where the model has none). Root mean square, metres.
  auto chamfer = [&](const Eigen::Isometry3d& X_TR, int stride) {
    Cloud::Ptr model_T =
        Transformed(*VisibleModelPoints(model, X_CT * X_TR, container.solid(), k, stride), X_TC);
    if (model_T->size() < 10) return std::numeric_limits<double>::infinity();
    SerialKdTree model_tree;
    model_tree.setInputCloud(model_T);
    std::vector<int> idx(1);
    std::vector<float> d2(1);
    double data_to_model = 0.0, model_to_data = 0.0;
    for (const auto& p : *target_T) {
      model_tree.nearestKSearch(p, 1, idx, d2);
      data_to_model += std::min(d2[0], 0.03f * 0.03f);
    }
    for (const auto& p : *model_T) {
      cluster_tree->nearestKSearch(p, 1, idx, d2);
      model_to_data += std::min(d2[0], 0.03f * 0.03f);
    }
    return std::sqrt(0.5 * (data_to_model / target_T->size() + model_to_data / model_T->size()));
  };
  // Coarse: every candidate yaw, one quick round on few points. Fine: the best few, to the end.
  std::vector<std::pair<double, Eigen::Isometry3d>> candidates;
  const double r0 = 0.5 * width * 0.6;
  for (int c = 0; c < o.yaw_candidates; ++c) {
    Eigen::Isometry3d X_TR = X_TR_of(centroid.x() + away.x() * r0, centroid.y() + away.y() * r0,
                                     2.0 * M_PI * c / o.yaw_candidates);
    refine(&X_TR, 6, 0.03, 10);
    candidates.emplace_back(chamfer(X_TR, 5), X_TR);
  }
  std::sort(candidates.begin(), candidates.end(),
            [](const auto& a, const auto& b) { return a.first < b.first; });
  std::vector<std::pair<double, Eigen::Isometry3d>> refined;
  for (std::size_t c = 0; c < std::min<std::size_t>(3, candidates.size()); ++c) {
    Eigen::Isometry3d X_TR = candidates[c].second;
    refine(&X_TR, 4, 0.015, 15);
    refine(&X_TR, 3, 0.008, 15);
    refined.emplace_back(chamfer(X_TR, 3), X_TR);
  }
  std::sort(refined.begin(), refined.end(),
            [](const auto& a, const auto& b) { return a.first < b.first; });
  // The winner, polished: ICP stops where the handle's few points stop pulling, so try it turned
  // a little either way about its axis, keep the turn the view explains best, and refine that on
  // every visible point.
  Eigen::Isometry3d best_X_TR = refined.front().second;
  {
    double best = chamfer(best_X_TR, 2);
    const Eigen::Isometry3d start_X_TR = best_X_TR;
    for (const double step_deg : {-8.0, -6.0, -4.0, -2.0, 2.0, 4.0, 6.0, 8.0}) {
      Eigen::Isometry3d turned = start_X_TR;
      turned.linear() =
          start_X_TR.linear() *
          Eigen::AngleAxisd(step_deg * M_PI / 180.0, Eigen::Vector3d::UnitZ()).toRotationMatrix();
      const double score = chamfer(turned, 2);
      if (score < best) {
        best = score;
        best_X_TR = turned;
      }
    }
  }
  refine(&best_X_TR, 1, 0.005, 15);
  // Two different yaws that fit about as well: the handle (what breaks the symmetry) is hidden.
  for (std::size_t c = 1; c < refined.size(); ++c) {
    const Eigen::Matrix3d R = refined[0].second.linear().transpose() * refined[c].second.linear();
    const double apart = std::abs(std::atan2(R(1, 0), R(0, 0)));
    if (apart > 15.0 * M_PI / 180.0 && refined[c].first < 1.05 * refined[0].first)
      result.yaw_ambiguous = true;
  }
  // A handle mostly hidden leaves a range of yaws, not a second one: turn the best pose about
  // the container's axis and see whether the view tells the difference.
  {
    const double best_score = chamfer(best_X_TR, 3);
    for (const double step_deg : {-30.0, -15.0, 15.0, 30.0}) {
      Eigen::Isometry3d turned = best_X_TR;
      turned.linear() =
          best_X_TR.linear() *
          Eigen::AngleAxisd(step_deg * M_PI / 180.0, Eigen::Vector3d::UnitZ()).toRotationMatrix();
      if (chamfer(turned, 3) < 1.05 * best_score) result.yaw_ambiguous = true;
    }
  }
  const double t_icp =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  // The fit as seen from the cluster: every observed point's distance to the posed model's
  // visible surface.
  {
    Cloud::Ptr model_C = VisibleModelPoints(model, X_CT * best_X_TR, container.solid(), k, 1);
    Cloud::Ptr model_T = Transformed(*model_C, X_TC);
    if (!model_T->empty()) {
      SerialKdTree tree;
      tree.setInputCloud(model_T);
      double sum = 0.0;
      std::vector<int> idx(1);
      std::vector<float> d2(1);
      for (const auto& p : *target_T) {
        tree.nearestKSearch(p, 1, idx, d2);
        sum += d2[0];
      }
      result.fit_rmse_m = std::sqrt(sum / target_T->size());
    } else {
      result.fit_rmse_m = std::numeric_limits<double>::infinity();
    }
  }
  result.X_CR = X_CT * best_X_TR;
  result.X_WR = depth_camera.X_WC * result.X_CR;
  const Eigen::Vector3d x_W = result.X_WR.linear().col(0);
  result.yaw_rad = std::atan2(x_W.y(), x_W.x());
  if (!(result.fit_rmse_m <= o.max_fit_rmse_m)) {
    char msg[200];
    std::snprintf(
        msg, sizeof msg,
        "poor fit: ICP residual %.1f mm over %d cluster points (at most %.1f mm accepted)",
        result.fit_rmse_m * 1000.0, result.cluster_points, o.max_fit_rmse_m * 1000.0);
    return finish(LocateStatus::kPoorFit, msg);
  }
  const double t_fit =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  result.regions = LabelRegions(container, result.X_WR, rgb_camera);
  result.stage_seconds = {
      {"cloud", t_cloud},
      {"plane_and_clusters", t_cluster - t_cloud},
      {"icp", t_icp - t_cluster},
      {"fit", t_fit - t_icp},
      {"regions",
       std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count() - t_fit}};
  char msg[200];
  std::snprintf(msg, sizeof msg, "found: %d cluster points, ICP residual %.1f mm",
                result.cluster_points, result.fit_rmse_m * 1000.0);
  return finish(LocateStatus::kOk, msg);
}

bool LocateOrRefuse(const cv::Mat& depth_mm, const sensors::Camera& depth_camera,
                    const geometry::Container* mesh, const sensors::Camera& rgb_camera,
                    const LocatorOptions& options, LocateResult& result, std::string& error) {
  try {
    result = Locate(depth_mm, depth_camera, mesh, rgb_camera, options);
    return true;
  } catch (const InputError& e) {
    error = e.what();
    return false;
  }
}

constexpr LocatorPlugin kPlugin{LocateOrRefuse};

}  // namespace
}  // namespace decant::perception

extern "C" __attribute__((visibility("default"))) const decant::perception::LocatorPlugin*
decant_locator_plugin(const char** build) {
  *build = DECANT_LOCATOR_ID;
  return &decant::perception::kPlugin;
}
