// Ray casting against hand-made meshes, with hits worked by hand: the distance in units of the
// direction's length, which mesh and triangle, the triangle's outward normal from its winding
// (also for a ray leaving a mesh from inside), misses, and the packet casts agreeing with the
// single one, tail packets included.
#include "decant/raycast/scene.h"

#include <cmath>
#include <random>
#include <vector>

#include <gtest/gtest.h>

namespace decant::raycast {
namespace {

// The unit cube [0, 1]^3, each face two triangles wound counter-clockwise from outside, in the
// order -Z, +Z, -X, +X, -Y, +Y (face f is triangles 2f and 2f + 1).
geometry::TriangleMesh UnitCube() {
  geometry::TriangleMesh m;
  const auto quad = [&m](Eigen::Vector3d a, Eigen::Vector3d b, Eigen::Vector3d c,
                         Eigen::Vector3d d) {
    const int i = static_cast<int>(m.vertices.size());
    m.vertices.insert(m.vertices.end(), {a, b, c, d});
    m.triangles.emplace_back(i, i + 1, i + 2);
    m.triangles.emplace_back(i, i + 2, i + 3);
  };
  quad({0, 0, 0}, {0, 1, 0}, {1, 1, 0}, {1, 0, 0});
  quad({0, 0, 1}, {1, 0, 1}, {1, 1, 1}, {0, 1, 1});
  quad({0, 0, 0}, {0, 0, 1}, {0, 1, 1}, {0, 1, 0});
  quad({1, 0, 0}, {1, 1, 0}, {1, 1, 1}, {1, 0, 1});
  quad({0, 0, 0}, {1, 0, 0}, {1, 0, 1}, {0, 0, 1});
  quad({0, 1, 0}, {0, 1, 1}, {1, 1, 1}, {1, 1, 0});
  return m;
}

Ray MakeRay(Eigen::Vector3f origin, Eigen::Vector3f direction) {
  Ray r;
  r.origin = origin;
  r.direction = direction;
  return r;
}

void ExpectHit(const Hit& h, float t, int mesh, Eigen::Vector3f normal, int face) {
  ASSERT_TRUE(h.hit());
  EXPECT_NEAR(h.t, t, 1e-5f);
  EXPECT_EQ(h.mesh, mesh);
  EXPECT_TRUE(h.normal.isApprox(normal, 1e-5f)) << h.normal.transpose();
  EXPECT_TRUE(h.triangle == 2 * face || h.triangle == 2 * face + 1) << h.triangle;
}

TEST(Scene, HitsACubeWhereWorkedByHand) {
  const geometry::TriangleMesh cube = UnitCube();
  ASSERT_NEAR(cube.SignedVolume(), 1.0, 1e-12);  // closed, outward
  Scene scene;
  EXPECT_EQ(scene.AddMesh(cube), 0);
  EXPECT_FALSE(scene.committed());
  scene.Commit();
  EXPECT_TRUE(scene.committed());
  EXPECT_EQ(scene.mesh_count(), 1);
  // Down onto the top face from 5 m: 4 m away, normal +Z (face 1).
  ExpectHit(scene.Cast(MakeRay({0.5f, 0.25f, 5.0f}, {0, 0, -1})), 4.0f, 0, {0, 0, 1}, 1);
  // The same with a direction twice as long: t is in units of its length.
  ExpectHit(scene.Cast(MakeRay({0.5f, 0.25f, 5.0f}, {0, 0, -2})), 2.0f, 0, {0, 0, 1}, 1);
  // Slanted onto the -X face from (-1, 0.5, 0.5) towards (0, 0.75, 0.5): t = 1, normal -X.
  ExpectHit(scene.Cast(MakeRay({-1.0f, 0.5f, 0.5f}, {1.0f, 0.25f, 0.0f})), 1.0f, 0, {-1, 0, 0}, 2);
  // From inside, out through +Y: the outward normal, whatever side the ray came from.
  ExpectHit(scene.Cast(MakeRay({0.5f, 0.5f, 0.5f}, {0, 1, 0})), 0.5f, 0, {0, 1, 0}, 5);
}

TEST(Scene, MissesAreEmptyAndTheRaysIntervalIsHonoured) {
  Scene scene;
  scene.AddMesh(UnitCube());
  scene.Commit();
  const Hit miss = scene.Cast(MakeRay({5, 5, 5}, {0, 0, 1}));
  EXPECT_FALSE(miss.hit());
  EXPECT_EQ(miss.mesh, -1);
  EXPECT_EQ(miss.triangle, -1);
  EXPECT_TRUE(std::isinf(miss.t));
  EXPECT_FALSE(scene.Cast(MakeRay({0.5f, 0.5f, 5.0f}, {0, 0, 1})).hit());  // pointing away
  Ray short_ray = MakeRay({0.5f, 0.5f, 5.0f}, {0, 0, -1});
  short_ray.t_far = 3.9f;  // stops short of the top face at 4
  EXPECT_FALSE(scene.Cast(short_ray).hit());
  Ray late = MakeRay({0.5f, 0.5f, 5.0f}, {0, 0, -1});
  late.t_near = 4.5f;  // starts past the top face: the bottom one, 5 m away, normal -Z
  ExpectHit(scene.Cast(late), 5.0f, 0, {0, 0, -1}, 0);
}

TEST(Scene, PlacesMeshesByTheirPoseAndNamesTheNearest) {
  Scene scene;
  EXPECT_EQ(scene.AddMesh(UnitCube()), 0);
  // The second cube 3 m along +X and turned a quarter about +Z: its faces' normals turn with it.
  Eigen::Isometry3d X_SM = Eigen::Isometry3d::Identity();
  X_SM.translation() = Eigen::Vector3d(4.0, 0.0, 0.0);
  X_SM.linear() = Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  EXPECT_EQ(scene.AddMesh(UnitCube(), X_SM), 1);  // occupies x in [3, 4], y in [0, 1]
  scene.Commit();
  EXPECT_EQ(scene.mesh_count(), 2);
  // Along +X from x = -1: the first cube at t = 1.
  ExpectHit(scene.Cast(MakeRay({-1.0f, 0.5f, 0.5f}, {1, 0, 0})), 1.0f, 0, {-1, 0, 0}, 2);
  // From between them: the second at t = 1; its face there is the cube's +Y face, turned to -X.
  ExpectHit(scene.Cast(MakeRay({2.0f, 0.5f, 0.5f}, {1, 0, 0})), 1.0f, 1, {-1, 0, 0}, 5);
  // A scene that gets another mesh must be committed again.
  scene.AddMesh(UnitCube());
  EXPECT_FALSE(scene.committed());
}

TEST(Scene, APlaneIsHitAtTheDistanceAlongTheRay) {
  geometry::TriangleMesh plane;  // 20 m square at z = 0, facing +Z
  plane.vertices = {{-10, -10, 0}, {10, -10, 0}, {10, 10, 0}, {-10, 10, 0}};
  plane.triangles = {{0, 1, 2}, {0, 2, 3}};
  Scene scene;
  scene.AddMesh(plane);
  scene.Commit();
  // From 1 m up at 45 degrees: sqrt(2) m along the unit direction.
  const Hit h = scene.Cast(MakeRay({0, 0, 1}, Eigen::Vector3f(1, 0, -1).normalized()));
  ASSERT_TRUE(h.hit());
  EXPECT_NEAR(h.t, std::sqrt(2.0f), 1e-5f);
  EXPECT_TRUE(h.normal.isApprox(Eigen::Vector3f(0, 0, 1)));
  // From below, the same plane: the same outward normal (the ray meets its back).
  const Hit back = scene.Cast(MakeRay({1, 1, -2}, {0, 0, 1}));
  ASSERT_TRUE(back.hit());
  EXPECT_NEAR(back.t, 2.0f, 1e-5f);
  EXPECT_TRUE(back.normal.isApprox(Eigen::Vector3f(0, 0, 1)));
}

void ExpectSameHit(const Hit& a, const Hit& b, std::size_t i) {
  EXPECT_EQ(a.mesh, b.mesh) << "ray " << i;
  EXPECT_EQ(a.triangle, b.triangle) << "ray " << i;
  if (a.hit() && b.hit()) {
    EXPECT_NEAR(a.t, b.t, 1e-5f) << "ray " << i;
    EXPECT_EQ(a.normal, b.normal) << "ray " << i;
  }
}

TEST(Scene, BatchAndFanCastsAgreeWithSingleCasts) {
  Scene scene;
  scene.AddMesh(UnitCube());
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.translation() = Eigen::Vector3d(0.5, 1.5, 0.0);
  scene.AddMesh(UnitCube(), X);
  scene.Commit();
  std::mt19937 rng(3);
  std::uniform_real_distribution<float> d(-1.0f, 1.0f);
  // 37 rays: two whole packets of 16 and a tail of 5.
  const Eigen::Vector3f origin(0.5f, 1.0f, 4.0f);
  const Eigen::Matrix3f R =
      Eigen::AngleAxisf(0.3f, Eigen::Vector3f(1, 1, 0).normalized()).toRotationMatrix();
  std::vector<Eigen::Vector3f> directions;
  std::vector<Ray> rays;
  for (int i = 0; i < 37; ++i) {
    directions.emplace_back(0.4f * d(rng), 0.4f * d(rng), -1.0f);
    rays.push_back(MakeRay(origin, R * directions.back()));
  }
  std::vector<Hit> batch(rays.size()), fan(rays.size());
  scene.CastBatch(rays, batch);
  scene.CastFan(origin, R, directions, fan);
  int hits = 0;
  for (std::size_t i = 0; i < rays.size(); ++i) {
    const Hit single = scene.Cast(rays[i]);
    ExpectSameHit(batch[i], single, i);
    ExpectSameHit(fan[i], single, i);
    hits += single.hit();
  }
  EXPECT_GT(hits, 5);  // the rays meet both cubes and miss them too
  EXPECT_LT(hits, 37);
  // A moved scene casts as before.
  Scene moved = std::move(scene);
  ExpectSameHit(moved.Cast(rays[0]), batch[0], 0);
}

}  // namespace
}  // namespace decant::raycast
