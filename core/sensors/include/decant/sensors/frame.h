// One moment of the rig: the three camera images, the wrist joint, and (in simulation) the
// truth that only evaluation may read.
//
// Images use OpenCV types and conventions: rgb is CV_8UC3 in OpenCV's BGR channel order;
// depth_mm is CV_16UC1 millimetres along the camera's +Z, 0 where there is no return (water
// returns nothing); thermal is CV_16UC1 raw counts, temperature by ThermalScale; truth_mask is
// CV_8UC1, 255 where liquid is visible in the RGB image.
#pragma once

#include <memory>
#include <optional>

#include <opencv2/core/mat.hpp>

namespace decant::sensors {

struct NoiseFreeImages;  // noise.h

// Raw thermal count to temperature: T[K] = raw * kelvin_per_count + offset_kelvin.
struct ThermalScale {
  double kelvin_per_count = 0.01;
  double offset_kelvin = 0.0;

  double ToCelsius(double raw) const { return raw * kelvin_per_count + offset_kelvin - 273.15; }
  double ToRaw(double celsius) const {
    return (celsius + 273.15 - offset_kelvin) / kelvin_per_count;
  }
};

// Simulated truth for one frame; volumes in ml. source + in_flight + target + spilled equals the
// initial volume.
struct FrameTruth {
  double source_ml = 0.0;
  double in_flight_ml = 0.0;
  double target_ml = 0.0;
  double spilled_ml = 0.0;
};

struct Frame {
  int index = 0;
  double time_s = 0.0;
  double wrist_angle_rad = 0.0;  // right_w2, as the robot reports it
  double wrist_velocity_rad_s = 0.0;
  std::optional<double> scale_ml;  // a scale reading under the target, when one was taken
  cv::Mat rgb;
  cv::Mat depth_mm;
  cv::Mat thermal;
  cv::Mat truth_mask;               // empty when there is no truth
  std::optional<FrameTruth> truth;  // only in simulation
  // Simulated cameras only: the images before their sensor noise and which noise made these, so
  // that a recording can store the noise-free images and name the noise instead of the noisy
  // bytes (dataset::SequenceMeta::sensor_noise_runs). Shared, never written into; null for a
  // real camera's frame, and ignored by everything but a recording.
  std::shared_ptr<const NoiseFreeImages> noise_free;
};

}  // namespace decant::sensors
