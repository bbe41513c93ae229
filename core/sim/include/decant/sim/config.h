// The simulator's one configuration: the rig, the liquid, the sensors, and every domain
// randomisation knob, with defaults. A knob given as a Range is drawn uniformly per sequence
// from the seed; set min = max to fix it. resources/sim/README.md documents each field and
// resources/sim/default.json holds the defaults (`decant-cli sim config` prints them).
#pragma once

#include <array>
#include <string>

#include <Eigen/Core>
#include <nlohmann/json.hpp>

#include "decant/sensors/camera.h"

namespace decant::sim {

struct Range {
  double min = 0.0;
  double max = 0.0;
  double mid() const { return 0.5 * (min + max); }
};

// A simulated camera is at most this many pixels on each side: rendering is per pixel on the
// CPU (an 8192x8192 camera would take minutes a frame). Real rigs' cameras are well inside it.
inline constexpr int kMaxSimCameraSide = 2048;

struct RigConfig {
  // The target container stands on the table at the world origin plus a uniform offset.
  double target_position_jitter_m = 0.015;  // [0, 0.1]
  bool randomise_target_yaw = true;
  // The wrist roll axis is parallel to world +X through this point; the source cup hangs with
  // its axis vertical through it when the wrist is at its upright angle.
  std::array<double, 3> wrist_pivot_W{0.0, 0.165, 0.22};
  double pivot_jitter_m = 0.004;  // [0, 0.05]
  double grip_height_m = 0.12;    // pivot above the source cup's base, along its axis
  // Baxter's right_w2 (wrist roll): limits from the URDF; upright at this joint angle.
  double wrist_upright_rad = 0.0;
  double wrist_limit_rad = 3.059;
  double wrist_velocity_limit_rad_s = 4.0;
  double wrist_response_s = 0.05;  // first-order lag of the joint's velocity servo
  // Cameras. RGB and depth are the Xtion's, depth registered to RGB (same pose and pixels).
  // Each within 10 m of the origin, and at least 5 cm apart.
  std::array<double, 3> camera_eye_W{-0.26, 0.0, 0.46};
  std::array<double, 3> camera_look_at_W{0.0, 0.02, 0.04};
  sensors::CameraIntrinsics rgb{640, 480, 570.3422, 570.3422, 319.5, 239.5};
  // The thermal camera sits just above the RGB camera: offset in the RGB camera's frame
  // (metres, -Y is up) and a small rotation (degrees about its X, Y, Z).
  std::array<double, 3> thermal_offset_C{0.0, -0.025, 0.0};
  std::array<double, 3> thermal_rotation_deg{0.3, -0.4, 0.6};
  sensors::CameraIntrinsics thermal{640, 512, 600.0, 600.0, 319.5, 255.5};
  // false: a colour-only rig (`--no-thermal`): no thermal images are rendered or recorded, and
  // the sequence's meta.json has no thermal camera. The RGB and depth images are the same.
  bool has_thermal = true;
  double camera_jitter_px = 0.25;  // per-frame image shake, standard deviation
  double frame_rate_hz = 30.0;
};

struct LiquidConfig {
  Range discharge_coefficient{0.55, 0.68};  // Cd of the weir law over the lip
  Range slosh_frequency_hz{2.5, 3.5};       // first sloshing mode of the source
  Range slosh_damping_ratio{0.06, 0.12};
  double stream_speed_factor = 0.9;         // exit speed / sqrt(2 g head)
  int physics_substeps = 4;                 // per frame, [1, 64]
  double water_temperature_c = 93.0;        // when poured; [-20, 100]
  double cooling_time_constant_s = 1800.0;  // Newtonian cooling toward the room
};

struct AppearanceConfig {
  Range light_intensity{0.75, 1.15};
  Range ambient{0.22, 0.40};
  Range light_elevation_deg{40.0, 75.0};
  Range light_azimuth_deg{-180.0, 180.0};
  double colour_jitter = 0.06;  // per channel, uniform +-, on every colour
  std::array<double, 3> table_colour{0.55, 0.42, 0.30};
  std::array<double, 3> liquid_tint{0.90, 0.95, 1.0};
  double liquid_tint_jitter = 0.05;
  Range liquid_darkening{0.70, 0.82};  // water darkens what is seen through it
  double refraction_px = 2.0;          // amplitude of the refraction-like shimmer
  double specular = 0.55;              // highlight strength on water
};

struct NoiseConfig {
  Range rgb_sigma{1.0, 3.0};          // 8-bit levels
  Range depth_noise_scale{0.8, 1.2};  // times the Kinect-like model 1.2 mm + 1.9 mm (z - 0.4)^2
  Range thermal_sigma_c{0.15, 0.35};
  Range thermal_blur_px{0.9, 1.6};  // Gaussian sigma
  double scale_sigma_ml = 1.0;      // scale readings at rest
};

struct ThermalConfig {
  double room_temperature_c = 22.0;    // [-20, 100]
  double room_variation_c = 0.6;       // slow pattern across the table
  double source_wall_fraction = 0.35;  // source cup wall: room + fraction (water - room)
  double wetted_wall_fraction = 0.45;  // target inner wall once wetted
  double outer_wall_fraction = 0.06;   // target outer wall, scaled by fill fraction
};

struct CalibrationSceneConfig {
  int board_cols = 9;  // squares; inner corners are cols-1 x rows-1
  int board_rows = 7;
  double square_m = 0.03;
  double sheet_m = 0.61;         // the aluminium sheet, square
  double plane_height_m = 0.05;  // boards lie near this height above the table
  double position_jitter_m = 0.06;
  double tilt_deg = 12.0;           // max tilt from lying flat
  Range heat_contrast_c{1.5, 4.0};  // black squares warmer than white
  Range thermal_blur_px{1.5, 3.0};
};

struct SimConfig {
  RigConfig rig;
  LiquidConfig liquid;
  AppearanceConfig appearance;
  NoiseConfig noise;
  ThermalConfig thermal;
  CalibrationSceneConfig calibration;

  // Throws InputError naming the field, its value and the condition.
  void Validate() const;
  nlohmann::json ToJson() const;
  // Missing fields keep their defaults; unknown fields are refused. `what` names the file.
  static SimConfig FromJson(const nlohmann::json& j, const std::string& what);
  static SimConfig Load(const std::string& path);
};

}  // namespace decant::sim
