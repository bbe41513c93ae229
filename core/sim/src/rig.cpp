#include "decant/sim/rig.h"

#include <algorithm>
#include <cmath>

namespace decant::sim {
namespace {

Rgb Jitter(const std::array<double, 3>& base, double amount, std::mt19937_64& rng) {
  std::uniform_real_distribution<double> u(-amount, amount);
  Rgb c;
  for (int k = 0; k < 3; ++k)
    c[k] = std::clamp(base[k] + u(rng), 0.0, 1.0);
  return c;
}

}  // namespace

double Uniform(std::mt19937_64& rng, const Range& range) {
  if (range.max <= range.min) return range.min;
  return std::uniform_real_distribution<double>(range.min, range.max)(rng);
}

SceneSample SceneSample::Draw(const SimConfig& config, const geometry::ContainerDefinition& target,
                              const geometry::ContainerDefinition& source, std::mt19937_64& rng) {
  SceneSample s;
  const auto& rig = config.rig;
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  s.X_WR = Eigen::Isometry3d::Identity();
  s.X_WR.translation() = Eigen::Vector3d(unit(rng) * rig.target_position_jitter_m,
                                         unit(rng) * rig.target_position_jitter_m, 0.0);
  if (rig.randomise_target_yaw) {
    s.X_WR.linear() =
        Eigen::AngleAxisd(unit(rng) * M_PI, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  }
  s.pivot_W = Eigen::Vector3d(rig.wrist_pivot_W[0], rig.wrist_pivot_W[1], rig.wrist_pivot_W[2]) +
              Eigen::Vector3d(unit(rng), unit(rng), unit(rng)) * rig.pivot_jitter_m;
  s.discharge_coefficient = Uniform(rng, config.liquid.discharge_coefficient);
  s.slosh_frequency_hz = Uniform(rng, config.liquid.slosh_frequency_hz);
  s.slosh_damping_ratio = Uniform(rng, config.liquid.slosh_damping_ratio);

  const auto& a = config.appearance;
  const double elevation = Uniform(rng, a.light_elevation_deg) * M_PI / 180.0;
  const double azimuth = Uniform(rng, a.light_azimuth_deg) * M_PI / 180.0;
  s.light_direction_W =
      Eigen::Vector3d(std::cos(elevation) * std::cos(azimuth),
                      std::cos(elevation) * std::sin(azimuth), std::sin(elevation));
  s.light_intensity = Uniform(rng, a.light_intensity);
  s.ambient = Uniform(rng, a.ambient);
  s.table_colour = Jitter(a.table_colour, a.colour_jitter, rng);
  s.target_outer = Jitter(target.colours.outer, a.colour_jitter, rng);
  s.target_inner = Jitter(target.colours.inner, a.colour_jitter, rng);
  s.source_colour = Jitter(source.colours.outer, a.colour_jitter, rng);
  s.liquid_tint = Jitter(a.liquid_tint, a.liquid_tint_jitter, rng);
  s.liquid_darkening = Uniform(rng, a.liquid_darkening);

  const auto& n = config.noise;
  s.rgb_sigma = Uniform(rng, n.rgb_sigma);
  s.depth_noise_scale = Uniform(rng, n.depth_noise_scale);
  s.thermal_sigma_c = Uniform(rng, n.thermal_sigma_c);
  s.thermal_blur_px = Uniform(rng, n.thermal_blur_px);
  return s;
}

Rig::Rig(const SimConfig& config, const SceneSample& sample)
    : X_WR_(sample.X_WR),
      pivot_W_(sample.pivot_W),
      grip_height_m_(config.rig.grip_height_m),
      wrist_upright_rad_(config.rig.wrist_upright_rad) {
  const auto& r = config.rig;
  rgb_.name = "rgb";
  rgb_.intrinsics = r.rgb;
  rgb_.X_WC = sensors::LookAt(
      Eigen::Vector3d(r.camera_eye_W[0], r.camera_eye_W[1], r.camera_eye_W[2]),
      Eigen::Vector3d(r.camera_look_at_W[0], r.camera_look_at_W[1], r.camera_look_at_W[2]));
  Eigen::Isometry3d X_CH = Eigen::Isometry3d::Identity();
  X_CH.translation() =
      Eigen::Vector3d(r.thermal_offset_C[0], r.thermal_offset_C[1], r.thermal_offset_C[2]);
  const double d = M_PI / 180.0;
  X_CH.linear() = (Eigen::AngleAxisd(r.thermal_rotation_deg[2] * d, Eigen::Vector3d::UnitZ()) *
                   Eigen::AngleAxisd(r.thermal_rotation_deg[1] * d, Eigen::Vector3d::UnitY()) *
                   Eigen::AngleAxisd(r.thermal_rotation_deg[0] * d, Eigen::Vector3d::UnitX()))
                      .toRotationMatrix();
  thermal_.name = "thermal";
  thermal_.intrinsics = r.thermal;
  thermal_.X_WC = rgb_.X_WC * X_CH;
}

Eigen::Isometry3d Rig::X_WS(double tilt_rad) const {
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.translation() = pivot_W_;
  X.linear() = Eigen::AngleAxisd(tilt_rad, Eigen::Vector3d::UnitX()).toRotationMatrix();
  Eigen::Isometry3d grip = Eigen::Isometry3d::Identity();
  grip.translation() = Eigen::Vector3d(0.0, 0.0, -grip_height_m_);
  return X * grip;
}

}  // namespace decant::sim
