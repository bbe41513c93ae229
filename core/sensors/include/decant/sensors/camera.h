// Pinhole cameras in OpenCV's convention: pixel (u, v) with u to the right and v down, pixel
// centres at integer coordinates; camera frame +X right, +Y down, +Z forward. Poses are X_WC
// (the camera C in the world W), metres.
#pragma once

#include <array>
#include <string>

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace decant::sensors {

struct CameraIntrinsics {
  int width = 640;
  int height = 480;
  double fx = 570.3422;  // pixels
  double fy = 570.3422;
  double cx = 319.5;
  double cy = 239.5;

  // Throws InputError naming `what`, the field, its value and the condition.
  void Validate(const std::string& what) const;
  Eigen::Matrix3d K() const;
};

struct Camera {
  std::string name;
  CameraIntrinsics intrinsics;
  Eigen::Isometry3d X_WC = Eigen::Isometry3d::Identity();

  // Unit direction, in W, of the ray through pixel (u, v).
  Eigen::Vector3d RayDirection_W(double u, double v) const;
  Eigen::Vector3d Origin_W() const { return X_WC.translation(); }
  // Pixel of a world point; z (depth along +Z of C) in `depth_m` if given. Points behind the
  // camera give NaN pixels.
  Eigen::Vector2d Project(const Eigen::Vector3d& p_W, double* depth_m = nullptr) const;
};

// A camera at `eye` looking at `target`, with image "up" as close to world +Z as possible.
Eigen::Isometry3d LookAt(const Eigen::Vector3d& eye, const Eigen::Vector3d& target);

// Why `X` is not a rigid transform within `max_translation_m` of the origin (a rotation that
// is not orthonormal with determinant +1 to 1e-3, a last row other than 0 0 0 1, a translation
// not finite or too far), or "" when it is one. An all-zero pose from a file is refused here.
std::string RigidTransformProblem(const Eigen::Isometry3d& X, double max_translation_m);

// Pose as a row-major 4x4 and back (for JSON and YAML).
std::array<double, 16> ToRowMajor(const Eigen::Isometry3d& X);
Eigen::Isometry3d FromRowMajor(const std::array<double, 16>& m);

}  // namespace decant::sensors
