// The paper's rig, made concrete for one sequence: where the target stands, where the wrist
// pivots, the cameras, and every randomised knob drawn from the seed.
//
// World W: the table top is z = 0, +Z up, +X away from the robot. The target container R stands
// near the origin; the source cup S hangs from Baxter's right wrist, whose roll joint (right_w2)
// turns it about a line parallel to +X through the pivot. At tilt 0 the cup is upright; tilting
// by theta turns its -Y side (its pouring lip) down, toward the target.
#pragma once

#include <cstdint>
#include <random>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "decant/geometry/container.h"
#include "decant/sensors/camera.h"
#include "decant/sim/config.h"

namespace decant::sim {

using Rgb = Eigen::Vector3d;  // linear colour, channels in [0, 1]

// What one sequence draws from the configuration's ranges.
struct SceneSample {
  Eigen::Isometry3d X_WR = Eigen::Isometry3d::Identity();  // target container on the table
  Eigen::Vector3d pivot_W = Eigen::Vector3d::Zero();
  double discharge_coefficient = 0.62;
  double slosh_frequency_hz = 3.0;
  double slosh_damping_ratio = 0.08;
  Eigen::Vector3d light_direction_W = Eigen::Vector3d::UnitZ();  // towards the light
  double light_intensity = 1.0;
  double ambient = 0.3;
  Rgb table_colour, target_outer, target_inner, source_colour, liquid_tint;
  double liquid_darkening = 0.75;
  double rgb_sigma = 2.0;
  double depth_noise_scale = 1.0;
  double thermal_sigma_c = 0.25;
  double thermal_blur_px = 1.2;

  static SceneSample Draw(const SimConfig& config, const geometry::ContainerDefinition& target,
                          const geometry::ContainerDefinition& source, std::mt19937_64& rng);
};

double Uniform(std::mt19937_64& rng, const Range& range);

class Rig {
 public:
  Rig(const SimConfig& config, const SceneSample& sample);

  const sensors::Camera& rgb_camera() const { return rgb_; }
  const sensors::Camera& depth_camera() const { return rgb_; }  // registered depth
  const sensors::Camera& thermal_camera() const { return thermal_; }
  const Eigen::Isometry3d& X_WR() const { return X_WR_; }

  // Tilt of the source cup from upright for a wrist joint angle, and back.
  double TiltForJoint(double joint_rad) const { return joint_rad - wrist_upright_rad_; }
  double JointForTilt(double tilt_rad) const { return tilt_rad + wrist_upright_rad_; }
  // Pose of the source cup for a tilt.
  Eigen::Isometry3d X_WS(double tilt_rad) const;

 private:
  sensors::Camera rgb_;
  sensors::Camera thermal_;
  Eigen::Isometry3d X_WR_;
  Eigen::Vector3d pivot_W_;
  double grip_height_m_;
  double wrist_upright_rad_;
};

}  // namespace decant::sim
