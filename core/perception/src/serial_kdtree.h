// A k-d tree for the locator's nearest-neighbour queries, in place of PCL's (private to
// perception: PCL's headers stay in this module's sources).
#pragma once

#include <cmath>
#include <memory>
#include <stdexcept>
#include <vector>

#include <pcl/point_types.h>
#include <pcl/search/kdtree.h>
#include <flann/flann.hpp>

namespace decant::perception {

// Nearest neighbours as PCL's k-d tree finds them (FLANN's single tree, 15 points a leaf, exact
// search), but instantiated from FLANN's headers in Decant's own sources. Debian's PCL is
// compiled with OpenMP, and FLANN opens a parallel region for every query, even of one point on
// one thread: setting that up, not the search, took most of the locator's time (perf: 29 % of a
// locate in GOMP_parallel and the futex calls under it, 4 % in the search itself). Decant is
// compiled without OpenMP, so here the same search runs without the region and finds the same
// neighbours. It serves nearest-k queries (the ICP's correspondences and fitness, the locator's
// fits); a radius query, or a subset of the cloud, is refused.
class SerialKdTree final : public pcl::search::KdTree<pcl::PointXYZ> {
 public:
  void setInputCloud(const PointCloudConstPtr& cloud,
                     const pcl::IndicesConstPtr& indices = pcl::IndicesConstPtr()) override {
    if (indices) throw std::logic_error("SerialKdTree: a cloud's subset is not served");
    input_ = cloud;
    points_.clear();
    mapping_.clear();
    index_.reset();
    // As PCL's tree: points that are not finite are left out, the rest keep their indices.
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

  int nearestKSearch(const pcl::PointXYZ& point, int k, pcl::Indices& k_indices,
                     std::vector<float>& k_sqr_distances) const override {
    k = std::min(k, static_cast<int>(mapping_.size()));
    k_indices.resize(static_cast<std::size_t>(std::max(k, 0)));
    k_sqr_distances.resize(k_indices.size());
    if (k <= 0) return 0;
    float query[3] = {point.x, point.y, point.z};

    flann::Matrix<int> found(k_indices.data(), 1, static_cast<std::size_t>(k));
    flann::Matrix<float> distances(k_sqr_distances.data(), 1, static_cast<std::size_t>(k));
    index_->knnSearch(flann::Matrix<float>(query, 1, 3), found, distances,
                      static_cast<std::size_t>(k), flann::SearchParams(-1, 0.0f));
    for (pcl::index_t& i : k_indices)
      i = mapping_[static_cast<std::size_t>(i)];
    return k;
  }

  int radiusSearch(const pcl::PointXYZ&, double, pcl::Indices&, std::vector<float>&,
                   unsigned int) const override {
    throw std::logic_error("SerialKdTree: radius search is not served");
  }

 private:
  using Index = flann::Index<flann::L2_Simple<float>>;
  std::vector<float> points_;
  std::vector<pcl::index_t> mapping_;
  std::unique_ptr<Index> index_;
};

}  // namespace decant::perception
