#include "decant/sensors/camera.h"

#include <cmath>
#include <limits>
#include <sstream>

#include "decant/base/error.h"

namespace decant::sensors {

void CameraIntrinsics::Validate(const std::string& what) const {
  auto fail = [&](const char* field, double value, const char* condition) {
    std::ostringstream msg;
    msg << what << ": " << field << " = " << value << ": expected " << condition;
    throw InputError(msg.str());
  };
  if (width < 16 || width > 8192) fail("width", width, "16..8192");
  if (height < 16 || height > 8192) fail("height", height, "16..8192");
  if (!(fx > 0.0 && std::isfinite(fx))) fail("fx", fx, "> 0");
  if (!(fy > 0.0 && std::isfinite(fy))) fail("fy", fy, "> 0");
  if (!(std::isfinite(cx) && cx >= 0.0 && cx <= width)) fail("cx", cx, "within the image");
  if (!(std::isfinite(cy) && cy >= 0.0 && cy <= height)) fail("cy", cy, "within the image");
}

Eigen::Matrix3d CameraIntrinsics::K() const {
  Eigen::Matrix3d k;
  k << fx, 0, cx, 0, fy, cy, 0, 0, 1;
  return k;
}

Eigen::Vector3d Camera::RayDirection_W(double u, double v) const {
  const Eigen::Vector3d d_C((u - intrinsics.cx) / intrinsics.fx,
                            (v - intrinsics.cy) / intrinsics.fy, 1.0);
  return (X_WC.linear() * d_C).normalized();
}

Eigen::Vector2d Camera::Project(const Eigen::Vector3d& p_W, double* depth_m) const {
  const Eigen::Vector3d p_C = X_WC.inverse() * p_W;
  if (depth_m != nullptr) *depth_m = p_C.z();
  if (!(p_C.z() > 0.0)) {
    const double nan = std::numeric_limits<double>::quiet_NaN();
    return {nan, nan};
  }
  return {intrinsics.fx * p_C.x() / p_C.z() + intrinsics.cx,
          intrinsics.fy * p_C.y() / p_C.z() + intrinsics.cy};
}

Eigen::Isometry3d LookAt(const Eigen::Vector3d& eye, const Eigen::Vector3d& target) {
  const Eigen::Vector3d z = (target - eye).normalized();
  Eigen::Vector3d x = z.cross(Eigen::Vector3d::UnitZ());
  if (x.norm() < 1e-9) x = Eigen::Vector3d::UnitX();
  x.normalize();
  const Eigen::Vector3d y = z.cross(x);
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.linear().col(0) = x;
  X.linear().col(1) = y;
  X.linear().col(2) = z;
  X.translation() = eye;
  return X;
}

std::array<double, 16> ToRowMajor(const Eigen::Isometry3d& X) {
  std::array<double, 16> m;
  const Eigen::Matrix4d M = X.matrix();
  for (int r = 0; r < 4; ++r) {
    for (int c = 0; c < 4; ++c)
      m[4 * r + c] = M(r, c);
  }
  return m;
}

std::string RigidTransformProblem(const Eigen::Isometry3d& X, double max_translation_m) {
  const Eigen::Matrix4d& M = X.matrix();
  if (!M.allFinite()) return "not finite";
  if (M.row(3) != Eigen::RowVector4d(0, 0, 0, 1)) return "last row is not 0 0 0 1";
  const Eigen::Matrix3d R = M.topLeftCorner<3, 3>();
  if ((R.transpose() * R - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff() > 1e-3 ||
      std::abs(R.determinant() - 1.0) > 1e-3)
    return "rotation is not orthonormal with determinant +1";
  if (M.topRightCorner<3, 1>().norm() > max_translation_m) {
    std::ostringstream why;
    why << "translation is " << M.topRightCorner<3, 1>().norm() << " m from the origin; expected "
        << "at most " << max_translation_m << " m";
    return why.str();
  }
  return "";
}

Eigen::Isometry3d FromRowMajor(const std::array<double, 16>& m) {
  Eigen::Matrix4d M;
  for (int r = 0; r < 4; ++r) {
    for (int c = 0; c < 4; ++c)
      M(r, c) = m[4 * r + c];
  }
  Eigen::Isometry3d X;
  X.matrix() = M;
  return X;
}

}  // namespace decant::sensors
