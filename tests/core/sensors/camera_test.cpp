// The pinhole camera in OpenCV's convention, against values worked by hand: K, projection,
// rays and their round trip through a posed camera, LookAt's frame, and the checks on
// intrinsics and poses that files are read through.
#include "decant/sensors/camera.h"

#include <cmath>
#include <random>

#include <gtest/gtest.h>

#include "decant/base/error.h"
#include "support/test_support.h"

namespace decant::sensors {
namespace {

Camera Centred() {
  Camera c;
  c.intrinsics = {640, 480, 500.0, 400.0, 320.0, 240.0};
  return c;
}

TEST(CameraIntrinsics, KIsTheUsualMatrix) {
  const Eigen::Matrix3d K = Centred().intrinsics.K();
  Eigen::Matrix3d expected;
  expected << 500, 0, 320, 0, 400, 240, 0, 0, 1;
  EXPECT_EQ(K, expected);
}

TEST(Camera, ProjectsKnownPointsAndSaysTheirDepth) {
  const Camera c = Centred();
  double z = 0.0;
  // (0.1, -0.05, 2): u = 500 * 0.05 + 320 = 345, v = 400 * -0.025 + 240 = 230.
  const Eigen::Vector2d px = c.Project({0.1, -0.05, 2.0}, &z);
  EXPECT_DOUBLE_EQ(px.x(), 345.0);
  EXPECT_DOUBLE_EQ(px.y(), 230.0);
  EXPECT_DOUBLE_EQ(z, 2.0);
  EXPECT_EQ(c.Project({0, 0, 1}), Eigen::Vector2d(320, 240));  // the principal point
  // Behind the camera, or on its plane: NaN pixels, the depth still said.
  const Eigen::Vector2d behind = c.Project({0.1, 0.1, -1.0}, &z);
  EXPECT_TRUE(std::isnan(behind.x()) && std::isnan(behind.y()));
  EXPECT_DOUBLE_EQ(z, -1.0);
  EXPECT_TRUE(std::isnan(c.Project({1, 0, 0}).x()));
}

TEST(Camera, APosedCameraProjectsWhereItsPoseSays) {
  // Moved 1 m along world +X: a world point 1 m further along +X projects as the origin did.
  Camera c = Centred();
  c.X_WC.translation() = Eigen::Vector3d(1.0, 0.0, 0.0);
  EXPECT_TRUE(c.Project({1.0, 0.0, 3.0}).isApprox(Eigen::Vector2d(320, 240)));
  EXPECT_EQ(c.Origin_W(), Eigen::Vector3d(1, 0, 0));
  // Turned half a turn about +Y: +Z of C is world -Z.
  c.X_WC.linear() = Eigen::AngleAxisd(M_PI, Eigen::Vector3d::UnitY()).toRotationMatrix();
  double z = 0.0;
  c.Project({1.0, 0.0, -2.0}, &z);
  EXPECT_NEAR(z, 2.0, 1e-12);
  EXPECT_TRUE(c.RayDirection_W(320, 240).isApprox(Eigen::Vector3d(0, 0, -1), 1e-12));
}

TEST(Camera, RaysAreUnitAndProjectBackToTheirPixel) {
  Camera c = Centred();
  c.X_WC = LookAt({-0.26, 0.0, 0.46}, {0.0, 0.02, 0.04});
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(0.0, 639.0), v(0.0, 479.0), t(0.1, 3.0);
  for (int i = 0; i < 200; ++i) {
    const double pu = u(rng), pv = v(rng);
    const Eigen::Vector3d d = c.RayDirection_W(pu, pv);
    EXPECT_NEAR(d.norm(), 1.0, 1e-12);
    double z = 0.0;
    const Eigen::Vector2d back = c.Project(c.Origin_W() + t(rng) * d, &z);
    EXPECT_NEAR(back.x(), pu, 1e-6);
    EXPECT_NEAR(back.y(), pv, 1e-6);
    EXPECT_GT(z, 0.0);
  }
  // The ray through pixel (u, v) of an unposed camera, by hand: ((u - cx) / fx, (v - cy) / fy, 1).
  const Eigen::Vector3d r = Centred().RayDirection_W(820.0, 640.0);
  EXPECT_TRUE(r.isApprox(Eigen::Vector3d(1.0, 1.0, 1.0).normalized(), 1e-12));
}

TEST(LookAt, LooksAtTheTargetWithImageUpTowardsWorldUp) {
  const Eigen::Vector3d eye(-0.26, 0.0, 0.46), target(0.0, 0.02, 0.04);
  const Eigen::Isometry3d X = LookAt(eye, target);
  EXPECT_EQ(RigidTransformProblem(X, 10.0), "");
  EXPECT_EQ(X.translation(), eye);
  EXPECT_TRUE(X.linear().col(2).isApprox((target - eye).normalized(), 1e-12));
  EXPECT_NEAR(X.linear().col(0).z(), 0.0, 1e-12);  // image rows level
  EXPECT_LT(X.linear().col(1).z(), 0.0);           // +Y of C (image down) points down
  Camera c = Centred();
  c.X_WC = X;
  const Eigen::Vector2d px = c.Project(target);
  EXPECT_NEAR(px.x(), 320.0, 1e-9);
  EXPECT_NEAR(px.y(), 240.0, 1e-9);
  // Straight down, where "up" is undefined: still a rotation, looking down.
  const Eigen::Isometry3d down = LookAt({0, 0, 1}, {0, 0, 0});
  EXPECT_EQ(RigidTransformProblem(down, 10.0), "");
  EXPECT_TRUE(down.linear().col(2).isApprox(Eigen::Vector3d(0, 0, -1), 1e-12));
}

TEST(RigidTransformProblem, SaysWhatIsWrongWithAPose) {
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  EXPECT_EQ(RigidTransformProblem(X, 1.0), "");
  X.translation() = Eigen::Vector3d(0.6, 0.0, 0.8);  // 1 m exactly: allowed
  EXPECT_EQ(RigidTransformProblem(X, 1.0), "");
  X.translation() = Eigen::Vector3d(3.0, 4.0, 0.0);
  EXPECT_EQ(RigidTransformProblem(X, 1.0),
            "translation is 5 m from the origin; expected at most 1 m");
  Eigen::Isometry3d mirror = Eigen::Isometry3d::Identity();
  mirror.linear()(2, 2) = -1.0;  // orthonormal, determinant -1
  EXPECT_EQ(RigidTransformProblem(mirror, 1.0), "rotation is not orthonormal with determinant +1");
  Eigen::Isometry3d scaled = Eigen::Isometry3d::Identity();
  scaled.linear() *= 1.01;
  EXPECT_EQ(RigidTransformProblem(scaled, 1.0), "rotation is not orthonormal with determinant +1");
  Eigen::Isometry3d row = Eigen::Isometry3d::Identity();
  row.matrix()(3, 0) = 0.5;
  EXPECT_EQ(RigidTransformProblem(row, 1.0), "last row is not 0 0 0 1");
  Eigen::Isometry3d nan = Eigen::Isometry3d::Identity();
  nan.matrix()(0, 3) = std::nan("");
  EXPECT_EQ(RigidTransformProblem(nan, 1.0), "not finite");
  EXPECT_NE(RigidTransformProblem(FromRowMajor({}), 1.0), "");  // all zeros, as a blank file
}

TEST(RowMajor, IsRowByRowAndRoundTrips) {
  Eigen::Isometry3d X = LookAt({0.1, 0.2, 0.3}, {0, 0, 0});
  const std::array<double, 16> m = ToRowMajor(X);
  EXPECT_EQ(m[3], 0.1);  // translation is the last column
  EXPECT_EQ(m[7], 0.2);
  EXPECT_EQ(m[11], 0.3);
  EXPECT_EQ(m[15], 1.0);
  EXPECT_EQ(m[1], X.linear()(0, 1));
  EXPECT_EQ(FromRowMajor(m).matrix(), X.matrix());
}

TEST(CameraIntrinsics, ValidateNamesTheCameraFieldValueAndCondition) {
  EXPECT_NO_THROW(CameraIntrinsics{}.Validate("rgb"));
  CameraIntrinsics k;
  k.width = 15;
  EXPECT_THROW_WITH(k.Validate("camera 'rgb'"), InputError, "camera 'rgb': width = 15", "16..8192");
  k = {};
  k.height = 9000;
  EXPECT_THROW_WITH(k.Validate("rgb"), InputError, "height = 9000", "16..8192");
  k = {};
  k.fx = 0.0;
  EXPECT_THROW_WITH(k.Validate("rgb"), InputError, "fx = 0", "> 0");
  k = {};
  k.fy = std::nan("");
  EXPECT_THROW_WITH(k.Validate("rgb"), InputError, "fy = nan", "> 0");
  k = {};
  k.cx = 641.0;
  EXPECT_THROW_WITH(k.Validate("rgb"), InputError, "cx = 641", "within the image");
  k = {};
  k.cy = -1.0;
  EXPECT_THROW_WITH(k.Validate("rgb"), InputError, "cy = -1", "within the image");
}

}  // namespace
}  // namespace decant::sensors
