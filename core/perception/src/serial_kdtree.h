// A k-d tree for the locator's nearest-neighbour queries, in place of PCL's (private to
// perception: PCL's headers stay in this module's sources).
#pragma once

#include <algorithm>
#include <cmath>
#include <memory>
#include <vector>

#include <flann/algorithms/dist.h>
#include <flann/algorithms/kdtree_single_index.h>
#include <pcl/point_types.h>
#include <pcl/search/kdtree.h>

#include "decant/base/error.h"

namespace decant::perception {

// FLANN's squared Euclidean distance, as a type of Decant's own. FLANN is header-only, and
// Debian's PCL exports its instantiations for flann::L2_Simple<float>; instantiated here for the
// same type, one copy of each function would stand for both in the process (the dynamic linker
// picks the first), so PCL's own trees would silently run this module's code. A distinct type
// gives distinct functions.
struct SerialL2 : flann::L2_Simple<float> {};

// Nearest neighbours as PCL's k-d tree finds them (FLANN's single tree, 15 points a leaf, exact
// search, points that are not finite left out), but instantiated from FLANN's headers in
// Decant's own sources. Debian's PCL is compiled with OpenMP, and FLANN opens a parallel region
// for every query, even of one point on one thread: setting that up, not the search, took most
// of the locator's time (perf: 29 % of a locate in GOMP_parallel and the futex calls under it,
// 4 % in the search itself). Decant is compiled without OpenMP, so here the same search runs
// without the region and finds the same neighbours. It serves nearest-k queries (the ICP's
// correspondences and fitness, the locator's fits) over a whole cloud; a radius query, a subset
// of the cloud, or PCL's point representation and epsilon (which it would ignore) are not for it.
class SerialKdTree final : public pcl::search::KdTree<pcl::PointXYZ> {
 public:
  SerialKdTree() = default;
  SerialKdTree(const SerialKdTree&) = delete;
  SerialKdTree& operator=(const SerialKdTree&) = delete;

  void setInputCloud(const PointCloudConstPtr& cloud,
                     const pcl::IndicesConstPtr& indices = pcl::IndicesConstPtr()) override {
    DECANT_DEMAND(cloud != nullptr && indices == nullptr);
    input_ = cloud;
    points_.clear();
    mapping_.clear();
    index_.reset();
    for (std::size_t i = 0; i < cloud->size(); ++i) {
      const pcl::PointXYZ& p = (*cloud)[i];
      if (!std::isfinite(p.x) || !std::isfinite(p.y) || !std::isfinite(p.z)) continue;
      points_.insert(points_.end(), {p.x, p.y, p.z});
      mapping_.push_back(static_cast<pcl::index_t>(i));
    }
    if (mapping_.empty()) return;
    index_ = std::make_unique<Index>(flann::Matrix<float>(points_.data(), mapping_.size(), 3),
                                     flann::KDTreeSingleIndexParams(15));
    index_->buildIndex();
  }

  // The k nearest (all of them when the cloud has fewer), nearest first; none for a query that is
  // not finite.
  int nearestKSearch(const pcl::PointXYZ& point, int k, pcl::Indices& k_indices,
                     std::vector<float>& k_sqr_distances) const override {
    k = std::clamp(k, 0, static_cast<int>(mapping_.size()));
    if (!std::isfinite(point.x) || !std::isfinite(point.y) || !std::isfinite(point.z)) k = 0;
    k_indices.resize(static_cast<std::size_t>(k));
    k_sqr_distances.resize(static_cast<std::size_t>(k));
    if (k == 0) return 0;
    float query[3] = {point.x, point.y, point.z};
    flann::Matrix<int> found(k_indices.data(), 1, static_cast<std::size_t>(k));
    flann::Matrix<float> distances(k_sqr_distances.data(), 1, static_cast<std::size_t>(k));
    index_->knnSearch(flann::Matrix<float>(query, 1, 3), found, distances,
                      static_cast<std::size_t>(k), flann::SearchParams(-1, 0.0f));
    for (pcl::index_t& i : k_indices) {
      DECANT_DEMAND(i >= 0 && static_cast<std::size_t>(i) < mapping_.size());
      i = mapping_[static_cast<std::size_t>(i)];
    }
    return k;
  }

  int radiusSearch(const pcl::PointXYZ&, double, pcl::Indices&, std::vector<float>&,
                   unsigned int) const override {
    DemandFailed("SerialKdTree serves nearest-k queries only", __FILE__, __LINE__);
  }

 private:
  using Index = flann::KDTreeSingleIndex<SerialL2>;
  std::vector<float> points_;
  std::vector<pcl::index_t> mapping_;
  std::unique_ptr<Index> index_;
};

}  // namespace decant::perception
