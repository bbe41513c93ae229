// What a camera sees of a posed container: one ray per pixel through its centre, and a ray looks
// inside when it enters the cavity no later than it meets the solid.
#include "decant/raycast/container_view.h"

#include <cmath>
#include <vector>

#include <gtest/gtest.h>

#include "decant/geometry/cavity.h"
#include "decant/geometry/mesh.h"
#include "decant/geometry/mesh_io.h"
#include "support/synthetic_meshes.h"
#include "support/test_support.h"

namespace decant::raycast {
namespace {

sensors::Camera Above(const Eigen::Vector3d& target, double height_m) {
  sensors::Camera c;
  c.intrinsics = {32, 24, 40.0, 40.0, 15.5, 11.5};
  c.X_WC = sensors::LookAt(target + Eigen::Vector3d(0, 0, height_m), target);
  return c;
}

TEST(CameraRays, OnePerPixelRowMajorThroughThePixelCentres) {
  const sensors::Camera c = Above({0, 0, 0}, 1.0);
  const std::vector<Ray> rays = CameraRays(c);
  ASSERT_EQ(rays.size(), 32u * 24u);
  for (const std::size_t i : {0ul, 31ul, 32ul * 11 + 15, rays.size() - 1}) {
    const int u = static_cast<int>(i % 32), v = static_cast<int>(i / 32);
    EXPECT_TRUE(rays[i].origin.isApprox(Eigen::Vector3f(0, 0, 1)));
    EXPECT_TRUE(rays[i].direction.isApprox(c.RayDirection_W(u, v).cast<float>(), 1e-6f)) << i;
    EXPECT_NEAR(rays[i].direction.norm(), 1.0f, 1e-6f);
  }
  // Pixel (15.5, 11.5) is the principal point: the four pixels round it look down symmetrically.
  const Eigen::Vector3f a = rays[32 * 11 + 15].direction, b = rays[32 * 12 + 16].direction;
  EXPECT_NEAR(a.z(), b.z(), 1e-6f);
  EXPECT_NEAR(a.x(), -b.x(), 1e-6f);
  EXPECT_LT(a.z(), -0.99f);
}

TEST(LooksInside, WhenTheCavityComesNoLaterThanTheSolidAndIsEntered) {
  Ray r;
  r.direction = {0, 0, -1};
  Hit solid, cavity;
  solid.mesh = cavity.mesh = 0;
  solid.t = 0.5f;
  cavity.t = 0.4f;
  cavity.normal = {0, 0, 1};  // facing the ray: entering
  EXPECT_TRUE(LooksInside(r, solid, cavity));
  cavity.t = 0.5f + 5e-5f;  // within the tolerance of the rim
  EXPECT_TRUE(LooksInside(r, solid, cavity));
  cavity.t = 0.6f;  // the wall is in the way
  EXPECT_FALSE(LooksInside(r, solid, cavity));
  cavity.t = 0.4f;
  cavity.normal = {0, 0, -1};  // leaving the cavity: seen from inside the wall
  EXPECT_FALSE(LooksInside(r, solid, cavity));
  cavity.normal = {0, 0, 1};
  EXPECT_FALSE(LooksInside(r, Hit{}, cavity));
  EXPECT_FALSE(LooksInside(r, solid, Hit{}));
}

TEST(CastAtContainer, LooksIntoABowlFromAboveAndPastItFromTheSide) {
  const geometry::Container& bowl = testing::BuiltinContainer("small_bowl");
  const Eigen::AlignedBox3d box = bowl.solid().Bounds();
  const Eigen::Vector3d centre = box.center();
  const sensors::Camera c = Above({centre.x(), centre.y(), box.min().z()}, 0.6);
  const std::vector<Ray> rays = CameraRays(c);
  // The bowl placed 1 m off along +Y: every ray misses it.
  Eigen::Isometry3d away = Eigen::Isometry3d::Identity();
  away.translation() = Eigen::Vector3d(0, 1.0, 0);
  const ContainerHits none = CastAtContainer(bowl, away, rays);
  ASSERT_EQ(none.solid.size(), rays.size());
  for (std::size_t i = 0; i < rays.size(); ++i)
    ASSERT_FALSE(none.solid[i].hit() || none.cavity[i].hit()) << i;
  // Where it stands: the centre pixel looks into it, onto its bottom; a corner sees past it.
  const ContainerHits hits = CastAtContainer(bowl, Eigen::Isometry3d::Identity(), rays);
  const std::size_t centre_px = 32 * 11 + 15, corner_px = 0;
  EXPECT_TRUE(LooksInside(rays[centre_px], hits.solid[centre_px], hits.cavity[centre_px]));
  EXPECT_TRUE(hits.solid[centre_px].hit());
  EXPECT_LT(hits.solid[centre_px].t, 0.6f);  // the bowl's floor is above its foot
  EXPECT_GT(hits.solid[centre_px].t, 0.6f - static_cast<float>(box.sizes().z()));
  EXPECT_FALSE(hits.solid[corner_px].hit());
  EXPECT_FALSE(LooksInside(rays[corner_px], hits.solid[corner_px], hits.cavity[corner_px]));
}

// A rough rim, cut at its lowest point, gives a jagged cut whose fan cap overlaps itself: some
// of the cap's triangles face down. A ray straight down through the opening must still look
// inside (the simulator's liquid, the thermal labels' region and the model-based observation all
// ask), so CastAtContainer casts at the view surface, which leaves those out.
TEST(CastAtContainer, EveryRayDownThroughARoughOpeningLooksInside) {
  const double r_in = 0.037;
  geometry::RoughenOptions rough;
  rough.sigma_m = 0.0003;
  rough.seed = 5;
  rough.max_triangles = 40000;
  testing::TempDir dir;
  geometry::SaveMesh(dir / "rough_cup.stl",
                     geometry::Roughened(testing::SolidCup(48, r_in, 0.042, 0.007, 0.1), rough));
  const geometry::Container cup = geometry::Container::FromMeshFile(dir / "rough_cup.stl", {});
  const geometry::Cavity& cavity = cup.cavity();
  Eigen::Vector3d axis = Eigen::Vector3d::Zero();
  for (const auto& p : cavity.rim_points())
    axis += p;
  axis /= static_cast<double>(cavity.rim_points().size());
  std::vector<Ray> rays;
  for (double x = -0.03; x <= 0.03; x += 0.001) {
    for (double y = -0.03; y <= 0.03; y += 0.001) {
      if (std::hypot(x, y) > r_in - 0.004) continue;
      Ray& r = rays.emplace_back();
      r.origin = Eigen::Vector3f(float(axis.x() + x), float(axis.y() + y),
                                 float(cavity.rim_height_m() + 0.05));
      r.direction = -Eigen::Vector3f::UnitZ();
    }
  }
  ASSERT_GT(rays.size(), 3000u);
  // The closed surface the volumes use: some rays meet a reversed cap triangle first.
  Scene closed;
  closed.AddMesh(cavity.surface());
  closed.Commit();
  int reversed = 0;
  for (const Ray& r : rays)
    reversed += closed.Cast(r).normal.dot(r.direction) > 0.0f ? 1 : 0;
  ASSERT_GT(reversed, 0) << "the cap overlaps itself";
  const ContainerHits hits = CastAtContainer(cup, Eigen::Isometry3d::Identity(), rays);
  int inside = 0;
  for (std::size_t i = 0; i < rays.size(); ++i)
    inside += LooksInside(rays[i], hits.solid[i], hits.cavity[i]) ? 1 : 0;
  EXPECT_EQ(inside, static_cast<int>(rays.size()));
  // A smooth cup's cap does not overlap itself: its view surface is its surface. The volumes are
  // the closed surface's, the reversed triangles counted.
  const geometry::Cavity smooth =
      geometry::Cavity::FromSolid(testing::SolidCup(48, r_in, 0.042, 0.007, 0.1));
  EXPECT_EQ(smooth.ViewSurface().triangles, smooth.surface().triangles);
  EXPECT_NEAR(cavity.capacity_ml(), smooth.capacity_ml(), 0.02 * smooth.capacity_ml());
}
}  // namespace
}  // namespace decant::raycast
