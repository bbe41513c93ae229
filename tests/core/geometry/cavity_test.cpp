#include "decant/geometry/cavity.h"

#include <algorithm>
#include <cmath>
#include <vector>

#include <gtest/gtest.h>

#include "decant/base/error.h"
#include "decant/geometry/container.h"
#include "decant/geometry/frames.h"
#include "support/synthetic_meshes.h"
#include "support/test_support.h"

namespace decant::geometry {
namespace {

using testing::FrustumVolume;
using testing::PolygonArea;

std::vector<Eigen::Vector3d> TopRing(const TriangleMesh& mesh) {
  const double top = mesh.Bounds().max().z();
  std::vector<Eigen::Vector3d> ring;
  for (const auto& v : mesh.vertices) {
    if (std::abs(v.z() - top) < 1e-12 && v.head<2>().norm() > 0.0) ring.push_back(v);
  }
  return ring;
}

Cavity CavityOf(const TriangleMesh& closed) {
  return Cavity(closed, TopRing(closed));
}

// The accuracy the issue asks for: within 0.1 % of capacity, against the exact volume of the
// tessellated shape.
constexpr double kRelativeTolerance = 1e-3;

TEST(VolumeBelow, PrismMatchesAreaTimesHeight) {
  const int n = 48;
  const double r = 0.04, z0 = 0.006, z1 = 0.106;
  const TriangleMesh prism = testing::Prism(n, r, z0, z1);
  const double capacity = PolygonArea(n, r) * (z1 - z0);
  for (double h : {0.0, 0.006, 0.01, 0.033, 0.05, 0.0999, 0.106, 0.2}) {
    const double expected = PolygonArea(n, r) * std::clamp(h - z0, 0.0, z1 - z0);
    EXPECT_NEAR(VolumeBelow(prism, Plane::Horizontal(h)), expected, kRelativeTolerance * capacity)
        << "h = " << h;
    EXPECT_NEAR(VolumeBelow(prism, Plane::Horizontal(h)), expected, 1e-12) << "exact, h = " << h;
  }
}

TEST(VolumeBelow, FrustumMatchesPrismatoidFormula) {
  const int n = 64;
  const double r0 = 0.03, r1 = 0.045, z0 = 0.0, z1 = 0.09;
  const TriangleMesh frustum = testing::Frustum(n, r0, r1, z0, z1);
  const double capacity = FrustumVolume(n, r0, r1, z1 - z0);
  for (double h : {0.01, 0.03, 0.0451, 0.08, 0.09}) {
    const double rh = r0 + (r1 - r0) * (h - z0) / (z1 - z0);
    EXPECT_NEAR(VolumeBelow(frustum, Plane::Horizontal(h)), FrustumVolume(n, r0, rh, h - z0),
                kRelativeTolerance * capacity * 1e-3)
        << "h = " << h;
  }
}

TEST(VolumeBelow, SphericalBowlMatchesStackedFrustums) {
  const int n = 96, rings = 24;
  const double R = 0.07, depth = 0.05;
  const TriangleMesh bowl = testing::SphericalBowl(n, rings, R, depth);
  const double capacity = testing::SphericalBowlVolume(n, rings, R, depth, depth);
  // The tessellated bowl is close to the true spherical cap, pi h^2 (3R - h) / 3.
  EXPECT_NEAR(capacity, M_PI * depth * depth * (3 * R - depth) / 3.0, 0.01 * capacity);
  for (double h : {0.002, 0.011, 0.025, 0.0333, 0.049}) {
    EXPECT_NEAR(VolumeBelow(bowl, Plane::Horizontal(h)),
                testing::SphericalBowlVolume(n, rings, R, depth, h), kRelativeTolerance * capacity)
        << "h = " << h;
  }
}

TEST(VolumeBelow, TiltedPlaneThroughCylinderAxisIsAreaTimesAxisHeight) {
  // Over a polygon with its centroid on the axis, the volume under a tilted plane is the area
  // times the plane's height on the axis, as long as the plane stays between the end caps.
  const int n = 64;
  const double r = 0.04, z0 = 0.0, z1 = 0.12;
  const TriangleMesh prism = testing::Prism(n, r, z0, z1);
  const double capacity = PolygonArea(n, r) * (z1 - z0);
  for (double tilt_deg : {5.0, 20.0, 35.0, 45.0}) {
    const double tilt = tilt_deg * M_PI / 180.0;
    const Eigen::Vector3d normal(std::sin(tilt) * std::cos(0.3), std::sin(tilt) * std::sin(0.3),
                                 std::cos(tilt));
    const double hc = 0.06;
    EXPECT_NEAR(VolumeBelow(prism, Plane::Through(Eigen::Vector3d(0, 0, hc), normal)),
                PolygonArea(n, r) * (hc - z0), kRelativeTolerance * capacity * 1e-3)
        << tilt_deg << " deg";
  }
}

TEST(VolumeBelow, CylindricalWedgeMatchesClosedForm) {
  // A plane through a diameter of the base at angle a cuts a wedge ("hoof") of volume
  // (2/3) r^3 tan a from a circular cylinder.
  const int n = 720;
  const double r = 0.04, height = 0.2;
  const TriangleMesh cylinder = testing::Prism(n, r, 0.0, height);
  const double capacity = M_PI * r * r * height;
  for (double a_deg : {10.0, 30.0, 60.0}) {
    const double a = a_deg * M_PI / 180.0;
    // Below the plane z = x tan a, on the side x > 0 ... the wedge is where 0 <= z <= x tan a.
    // Points below the plane with normal (-sin a, 0, cos a) through the origin: z cos a <= x sin a.
    const Plane plane{Eigen::Vector3d(-std::sin(a), 0.0, std::cos(a)), 0.0};
    EXPECT_NEAR(VolumeBelow(cylinder, plane), 2.0 / 3.0 * r * r * r * std::tan(a),
                kRelativeTolerance * capacity)
        << a_deg << " deg";
  }
}

TEST(VolumeBelow, PropertiesMonotoneInHeightAndInvariantUnderRotation) {
  const TriangleMesh bowl = testing::SphericalBowl(64, 16, 0.07, 0.05);
  double last = -1.0;
  for (int i = 0; i <= 100; ++i) {
    const double v = VolumeBelow(bowl, Plane::Horizontal(0.05 * i / 100.0));
    EXPECT_GE(v, last);
    last = v;
  }
  // Rotating the mesh and the plane together keeps the volume.
  const Plane plane =
      Plane::Through(Eigen::Vector3d(0.01, 0, 0.03), Eigen::Vector3d(0.2, -0.1, 1.0));
  const double v = VolumeBelow(bowl, plane);
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.linear() =
      Eigen::AngleAxisd(1.1, Eigen::Vector3d(0.3, 1.0, -0.2).normalized()).toRotationMatrix();
  X.translation() = Eigen::Vector3d(0.5, 0.2, 0.7);
  TriangleMesh moved = bowl;
  moved.Transform(X);
  const Plane moved_plane{X.linear() * plane.normal,
                          plane.offset + (X.linear() * plane.normal).dot(X.translation())};
  EXPECT_NEAR(VolumeBelow(moved, moved_plane), v, 1e-12);
}

TEST(Cavity, HeightForVolumeInvertsVolumeAtHeight) {
  const Cavity bowl = CavityOf(testing::SphericalBowl(96, 24, 0.07, 0.05));
  const Cavity cup = CavityOf(testing::Frustum(96, 0.035, 0.042, 0.008, 0.1));
  for (const Cavity* cavity : {&bowl, &cup}) {
    for (double f : {0.0, 0.01, 0.2, 0.5, 0.77, 0.99, 1.0}) {
      const double h =
          cavity->floor_height_m() + f * (cavity->rim_height_m() - cavity->floor_height_m());
      const double v = cavity->VolumeAtHeightMl(h);
      EXPECT_NEAR(cavity->HeightForVolumeM(v), h, 1e-4) << "within 0.1 mm at f = " << f;
      EXPECT_NEAR(cavity->HeightForVolumeM(v), h, 1e-7) << "and in fact far better";
    }
  }
}

// The upright cut passes over the triangles above it without clipping them, and the fill table
// cuts each height its bisections share once: both are the general cut's numbers, bit for bit, on
// a built-in mug, a bowl and a mesh with a foot and a handle.
TEST(Cavity, UprightCutsAndTheFillTableAreTheGeneralCutsBitForBit) {
  const Cavity bowl = CavityOf(testing::SphericalBowl(96, 24, 0.07, 0.05));
  const Container mug = testing::BuiltinContainer("tan_mug");
  const Container scan = testing::BuiltinContainer("redgray_mug");
  for (const Cavity* cavity : {&bowl, &mug.cavity(), &scan.cavity()}) {
    const double lo = cavity->floor_height_m(), hi = cavity->rim_height_m();
    // Between the vertices, and at each vertex height and the doubles either side of it, where
    // a triangle's lowest corner meets the plane.
    std::vector<double> heights;
    for (int k = 1; k < 400; ++k)
      heights.push_back(lo + (hi - lo) * k / 400.0);
    for (const auto& v : cavity->surface().vertices) {
      for (double h : {std::nextafter(v.z(), -1.0), v.z(), std::nextafter(v.z(), 1.0)})
        if (h > lo && h < hi) heights.push_back(h);
    }
    std::sort(heights.begin(), heights.end());
    heights.erase(std::unique(heights.begin(), heights.end()), heights.end());
    ASSERT_GT(heights.size(), 402u);
    for (double h : heights) {
      EXPECT_EQ(cavity->VolumeAtHeightMl(h),
                std::clamp(cavity->VolumeBelowMl(Plane::Horizontal(h)), 0.0, cavity->capacity_ml()))
          << "at " << h << " m";
    }
    std::vector<double> volumes;
    for (double v = 0.0; v < cavity->capacity_ml(); v += 1.0)
      volumes.push_back(v);
    volumes.push_back(cavity->capacity_ml());
    const std::vector<double> table = cavity->FillHeightTable(volumes);
    ASSERT_EQ(table.size(), volumes.size());
    for (std::size_t i = 0; i < volumes.size(); ++i)
      EXPECT_EQ(table[i], cavity->HeightForVolumeM(volumes[i])) << volumes[i] << " ml";
    const std::vector<double> over{10.0, cavity->capacity_ml() + 1.0};
    EXPECT_THROW_WITH(cavity->FillHeightTable(over), InputError, "capacity");
  }
}

TEST(Cavity, CapacityIsVolumeToTheLowestRimPoint) {
  const int n = 64;
  const TriangleMesh frustum = testing::Frustum(n, 0.035, 0.042, 0.008, 0.1);
  const Cavity cavity = CavityOf(frustum);
  EXPECT_NEAR(cavity.capacity_ml(), FrustumVolume(n, 0.035, 0.042, 0.092) * kCubicMetresToMl, 1e-6);
  EXPECT_NEAR(cavity.rim_height_m(), 0.1, 1e-12);
  EXPECT_NEAR(cavity.floor_height_m(), 0.008, 1e-12);
  EXPECT_THROW_WITH(cavity.HeightForVolumeM(cavity.capacity_ml() + 1.0), InputError, "capacity");
  EXPECT_THROW_WITH(cavity.HeightForVolumeM(-1.0), InputError, "outside");
}

TEST(Cavity, TiltedCapacityOfCylinderMatchesClosedForm) {
  // Tilted by a towards a rim vertex, a cylinder holds A (H - r tan a) while the spill plane
  // stays above the floor.
  const int n = 64;
  const double r = 0.04, floor = 0.005, rim = 0.125, depth = rim - floor;
  const Cavity cavity = CavityOf(testing::Prism(n, r, floor, rim));
  for (double a_deg : {0.0, 10.0, 30.0, 50.0}) {
    const double a = a_deg * M_PI / 180.0;
    ASSERT_LE(2 * r * std::tan(a), depth);
    const Eigen::Vector3d up_R(-std::sin(a), 0.0, std::cos(a));
    EXPECT_NEAR(cavity.CapacityWhenTiltedMl(up_R),
                PolygonArea(n, r) * (depth - r * std::tan(a)) * kCubicMetresToMl, 1e-6)
        << a_deg << " deg";
  }
}

TEST(Cavity, RefusesAnOpenSurface) {
  TriangleMesh prism = testing::Prism(16, 0.04, 0.0, 0.1);
  prism.triangles.pop_back();
  EXPECT_THROW_WITH(Cavity(prism, TopRing(prism)), InputError, "open edges");
}

TEST(CavityFromSolid, SolidCupGivesItsInnerCylinder) {
  const int n = 96;
  const double r_in = 0.037, r_out = 0.042, bottom = 0.007, rim = 0.1;
  const Cavity cavity = Cavity::FromSolid(testing::SolidCup(n, r_in, r_out, bottom, rim));
  EXPECT_NEAR(cavity.rim_height_m(), rim, 2e-6);
  EXPECT_NEAR(cavity.floor_height_m(), bottom, 1e-12);
  const double capacity = PolygonArea(n, r_in) * (rim - bottom) * kCubicMetresToMl;
  EXPECT_NEAR(cavity.capacity_ml(), capacity, kRelativeTolerance * capacity);
  EXPECT_NEAR(cavity.VolumeAtHeightMl(0.05),
              PolygonArea(n, r_in) * (0.05 - bottom) * kCubicMetresToMl,
              kRelativeTolerance * capacity);
  EXPECT_TRUE(CheckClosed(cavity.surface()).closed());
  // Rim points are on the inner rim.
  for (const auto& p : cavity.rim_points())
    EXPECT_NEAR(p.head<2>().norm(), r_in, 1e-3);
}

TEST(CavityFromSolid, UnevenRimSpillsAtItsLowestPoint) {
  // Lower one rim vertex: the cavity's rim is now that low point.
  TriangleMesh cup = testing::SolidCup(48, 0.037, 0.042, 0.007, 0.1);
  int lowered = 0;
  for (auto& v : cup.vertices) {
    if (std::abs(v.z() - 0.1) < 1e-12 && v.x() > 0.03 && std::abs(v.y()) < 1e-9) {
      v.z() = 0.09;
      ++lowered;
    }
  }
  ASSERT_EQ(lowered, 2);  // the inner and the outer rim vertex at angle 0
  const Cavity cavity = Cavity::FromSolid(cup);
  EXPECT_NEAR(cavity.rim_height_m(), 0.09, 2e-6);
}

TEST(CavityFromSolid, RefusesASolidBlock) {
  EXPECT_THROW_WITH(Cavity::FromSolid(testing::Prism(32, 0.04, 0.0, 0.1)), InputError, "no cavity");
}

TEST(CavityFromSolid, RefusesAnOpenMesh) {
  TriangleMesh cup = testing::SolidCup(32, 0.037, 0.042, 0.007, 0.1);
  cup.triangles.erase(cup.triangles.begin() + 40);
  EXPECT_THROW_WITH(Cavity::FromSolid(cup), InputError, "open edges");
}

TEST(CavityFromSolid, BadOptionsNameTheField) {
  CavityExtractionOptions options;
  options.coarse_levels = 2;
  EXPECT_THROW_WITH(Cavity::FromSolid(testing::SolidCup(16, 0.03, 0.04, 0.01, 0.1), options),
                    InputError, "coarse_levels = 2");
}

}  // namespace
}  // namespace decant::geometry

namespace decant::geometry {
namespace {

TEST(Cavity, LipTiltIsWhereTheTiltedCapacityMeetsTheVolume) {
  const Cavity cup = Cavity(testing::Frustum(96, 0.036, 0.04, 0.005, 0.245), [] {
    std::vector<Eigen::Vector3d> rim;
    for (int j = 0; j < 96; ++j) {
      const double a = 2 * M_PI * j / 96;
      rim.emplace_back(0.04 * std::cos(a), 0.04 * std::sin(a), 0.245);
    }
    return rim;
  }());
  double last = 0.0;
  for (double v : {400.0, 300.0, 200.0, 100.0, 10.0}) {
    const double tilt = cup.LipTiltRad(v);
    EXPECT_NEAR(cup.CapacityWhenTiltedMl(UpWhenTilted(tilt)), v, 0.01);
    EXPECT_GT(cup.CapacityWhenTiltedMl(UpWhenTilted(tilt - 0.01)), v);
    EXPECT_GT(tilt, last);  // less liquid pours later
    last = tilt;
  }
  EXPECT_THROW_WITH(cup.LipTiltRad(5000.0), InputError, "capacity");
}

}  // namespace
}  // namespace decant::geometry
