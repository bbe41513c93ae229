#include "decant/geometry/mesh.h"

#include <cmath>

#include <gtest/gtest.h>

#include "decant/base/error.h"

#include "support/synthetic_meshes.h"

namespace decant::geometry {
namespace {

using testing::PolygonArea;
using testing::Prism;

TEST(TriangleMesh, SignedVolumeOfPrismIsAreaTimesHeight) {
  const TriangleMesh prism = Prism(32, 0.05, 0.01, 0.11);
  EXPECT_NEAR(prism.SignedVolume(), PolygonArea(32, 0.05) * 0.10, 1e-12);
}

TEST(TriangleMesh, FlippingNegatesVolume) {
  TriangleMesh prism = Prism(16, 0.05, 0.0, 0.1);
  const double v = prism.SignedVolume();
  prism.FlipOrientation();
  EXPECT_NEAR(prism.SignedVolume(), -v, 1e-15);
}

TEST(TriangleMesh, RigidMotionKeepsVolume) {
  TriangleMesh prism = Prism(24, 0.04, 0.0, 0.08);
  const double v = prism.SignedVolume();
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.linear() = Eigen::AngleAxisd(0.7, Eigen::Vector3d(1, 2, 3).normalized()).toRotationMatrix();
  X.translation() = Eigen::Vector3d(10.0, -3.0, 2.0);
  prism.Transform(X);
  EXPECT_NEAR(prism.SignedVolume(), v, 1e-12);
}

TEST(CheckClosed, ClosedPrismHasNoBoundary) {
  const ClosednessReport r = CheckClosed(Prism(12, 0.05, 0.0, 0.1));
  EXPECT_TRUE(r.closed());
  EXPECT_EQ(r.nonmanifold_edges, 0u);
}

TEST(CheckClosed, RemovingATriangleOpensThreeEdges) {
  TriangleMesh prism = Prism(12, 0.05, 0.0, 0.1);
  prism.triangles.erase(prism.triangles.begin() + 5);
  EXPECT_EQ(CheckClosed(prism).boundary_edges, 3u);
}

TEST(CheckClosed, TwoPrismsTouchingAlongAnEdgeArePinchedButClosed) {
  // Two cubes sharing one edge: four triangles on it, still a closed chain.
  TriangleMesh a = Prism(4, 1.0, 0.0, 1.0);
  TriangleMesh b = a;
  // Mirror about x = 1: the vertical edge at (1, 0) is shared by both.
  b.vertices.clear();
  for (const auto& v : a.vertices)
    b.vertices.push_back(Eigen::Vector3d(2.0 - v.x(), v.y(), v.z()));
  b.FlipOrientation();
  TriangleMesh both = a;
  both.Append(b);
  RepairMesh(&both, 1e-9);
  const ClosednessReport r = CheckClosed(both);
  EXPECT_TRUE(r.closed());
  EXPECT_GT(r.nonmanifold_edges, 0u);
}

TEST(RepairMesh, WeldsSplitVerticesAndDropsDegenerates) {
  // A prism whose triangles each have their own vertices, as an STL file stores them.
  const TriangleMesh shared = Prism(8, 0.05, 0.0, 0.1);
  TriangleMesh soup;
  for (const auto& t : shared.triangles) {
    const int base = static_cast<int>(soup.vertices.size());
    for (int k = 0; k < 3; ++k)
      soup.vertices.push_back(shared.vertices[t[k]] + Eigen::Vector3d::Constant(1e-9 * k));
    soup.triangles.emplace_back(base, base + 1, base + 2);
  }
  soup.triangles.emplace_back(0, 0, 1);         // degenerate
  soup.triangles.push_back(soup.triangles[3]);  // duplicate
  EXPECT_FALSE(CheckClosed(soup).closed());
  const RepairReport report = RepairMesh(&soup, 1e-7);
  EXPECT_EQ(soup.vertices.size(), shared.vertices.size());
  EXPECT_EQ(report.removed_degenerate, 1u);
  EXPECT_EQ(report.removed_duplicates, 1u);
  EXPECT_TRUE(CheckClosed(soup).closed());
  EXPECT_NEAR(soup.SignedVolume(), shared.SignedVolume(), 1e-9);
}

TEST(RepairMesh, FlipsAnInsideOutMesh) {
  TriangleMesh prism = Prism(8, 0.05, 0.0, 0.1);
  prism.FlipOrientation();
  const RepairReport report = RepairMesh(&prism, 0.0);
  EXPECT_TRUE(report.flipped);
  EXPECT_GT(prism.SignedVolume(), 0.0);
  EXPECT_FALSE(report.Describe().empty());
}

TEST(Roughened, SubdividesWithinTheBudgetThenMovesEachVertexAlongItsNormal) {
  const TriangleMesh prism = Prism(12, 0.04, 0.0, 0.09);
  RoughenOptions smooth;
  smooth.sigma_m = 0.0;
  smooth.max_triangles = 5000;
  const TriangleMesh split = Roughened(prism, smooth);
  // Split in four while that stays within the budget: as far as it goes, no further.
  EXPECT_LE(split.triangles.size(), smooth.max_triangles);
  EXPECT_GT(split.triangles.size() * 4, smooth.max_triangles);
  EXPECT_EQ(split.triangles.size() % prism.triangles.size(), 0u);
  EXPECT_TRUE(CheckClosed(split).closed());
  EXPECT_NEAR(split.SignedVolume(), prism.SignedVolume(), 1e-12) << "midpoints change nothing";

  RoughenOptions rough = smooth;
  rough.sigma_m = 0.0003;
  rough.seed = 7;
  const TriangleMesh r = Roughened(prism, rough);
  ASSERT_EQ(r.vertices.size(), split.vertices.size());
  EXPECT_EQ(r.triangles, split.triangles);
  EXPECT_TRUE(CheckClosed(r).closed()) << "shared midpoints: no cracks";
  double sum_sq = 0.0;
  for (std::size_t v = 0; v < r.vertices.size(); ++v)
    sum_sq += (r.vertices[v] - split.vertices[v]).squaredNorm();
  EXPECT_NEAR(std::sqrt(sum_sq / r.vertices.size()), rough.sigma_m, 0.1 * rough.sigma_m);
  EXPECT_NEAR(r.SignedVolume(), prism.SignedVolume(), 0.01 * prism.SignedVolume());

  EXPECT_EQ(Roughened(prism, rough).vertices, r.vertices) << "seeded";
  rough.seed = 8;
  EXPECT_NE(Roughened(prism, rough).vertices, r.vertices);
}

TEST(Roughened, RefusesAnEmptyOrOpenMeshAndOptionsOutOfRange) {
  TriangleMesh open = Prism(12, 0.04, 0.0, 0.09);
  open.triangles.pop_back();
  EXPECT_THROW(Roughened(open, {}), InputError);
  RoughenOptions loud;
  loud.sigma_m = 0.003;
  EXPECT_THROW(Roughened(Prism(12, 0.04, 0.0, 0.09), loud), InputError);
  loud.sigma_m = std::nan("");
  EXPECT_THROW(Roughened(Prism(12, 0.04, 0.0, 0.09), loud), InputError);
  EXPECT_THROW(Roughened(TriangleMesh{}, {}), InputError) << "empty: closed, but nothing to split";
  RoughenOptions huge;
  huge.max_triangles = 2000000;
  EXPECT_THROW(Roughened(Prism(12, 0.04, 0.0, 0.09), huge), InputError);
}

}  // namespace
}  // namespace decant::geometry
