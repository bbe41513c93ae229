// The locator's own k-d tree finds what PCL's finds, neighbour for neighbour: on random clouds
// with points that are not finite among them, for one and several neighbours, for more
// neighbours than there are points, and again after another cloud is put in the same tree (as
// every ICP round does). PCL's tree here runs PCL's own build of FLANN: the locator's tree
// instantiates FLANN for a distance type of its own (SerialL2), so neither stands in for the
// other.
#include "serial_kdtree.h"

#include <limits>
#include <random>

#include <gtest/gtest.h>

namespace decant::perception {
namespace {

using Cloud = pcl::PointCloud<pcl::PointXYZ>;
constexpr float kNan = std::numeric_limits<float>::quiet_NaN();

TEST(SerialKdTree, FindsTheNeighboursPclsTreeFinds) {
  std::mt19937 rng(17);
  std::uniform_real_distribution<float> u(-0.2f, 0.2f);
  SerialKdTree tree;  // one tree for every cloud, as the ICP reuses its own
  for (const int points : {1, 7, 500, 4000}) {
    SCOPED_TRACE(points);
    Cloud::Ptr cloud(new Cloud);
    for (int i = 0; i < points; ++i) {
      cloud->push_back(pcl::PointXYZ(u(rng), u(rng), u(rng)));
      if (i % 97 == 3) cloud->push_back(pcl::PointXYZ(kNan, 0, 0));
      if (i % 89 == 5)
        cloud->push_back(pcl::PointXYZ(0, 0, std::numeric_limits<float>::infinity()));
    }
    pcl::search::KdTree<pcl::PointXYZ> pcl_tree;
    pcl_tree.setInputCloud(cloud);
    tree.setInputCloud(cloud);
    for (const int k : {1, 5, points + 3}) {
      for (int q = 0; q < 200; ++q) {
        const pcl::PointXYZ query(u(rng), u(rng), u(rng));
        pcl::Indices want, got;
        std::vector<float> want_d2, got_d2;
        const int n = pcl_tree.nearestKSearch(query, k, want, want_d2);
        ASSERT_EQ(tree.nearestKSearch(query, k, got, got_d2), n);
        ASSERT_EQ(got, want) << "k " << k;
        ASSERT_EQ(got_d2, want_d2) << "k " << k;
      }
    }
  }
}

TEST(SerialKdTree, AnEmptyCloudOrAQueryNotFiniteHasNoNeighbours) {
  SerialKdTree tree;
  tree.setInputCloud(Cloud::Ptr(new Cloud));
  pcl::Indices found{4};
  std::vector<float> d2{1.0f};
  EXPECT_EQ(tree.nearestKSearch(pcl::PointXYZ(0, 0, 0), 3, found, d2), 0);
  EXPECT_TRUE(found.empty());
  Cloud::Ptr one(new Cloud);
  one->push_back(pcl::PointXYZ(0.1f, 0.0f, 0.0f));
  tree.setInputCloud(one);
  EXPECT_EQ(tree.nearestKSearch(pcl::PointXYZ(0, 0, 0), 1, found, d2), 1);
  EXPECT_EQ(tree.nearestKSearch(pcl::PointXYZ(kNan, 0, 0), 1, found, d2), 0);
  EXPECT_TRUE(found.empty());
}

TEST(SerialKdTreeDeathTest, RefusesARadiusQuery) {
  SerialKdTree tree;
  pcl::Indices found;
  std::vector<float> d2;
  EXPECT_DEATH(tree.radiusSearch(pcl::PointXYZ(0, 0, 0), 0.1, found, d2, 0),
               "nearest-k queries only");
}

}  // namespace
}  // namespace decant::perception
