// The simulated cameras' sensor noise, as a pure function of a seed and a frame index.
//
// The simulator renders noise-free images and adds this noise to what its cameras deliver. A
// simulated sequence may store the noise-free images and name the noise in its meta.json
// ("sensor_noise"); its reader then adds the same noise again when a frame is read, bit for
// bit, so a frame reads the same whichever way it was stored. Noise-free PNGs are several times
// smaller and faster to write than noisy ones, which no lossless coder can shrink.
//
// The model, per pixel, with n a standard normal drawn from a fixed table (model version 1):
//   rgb      each 8-bit channel + round(rgb_sigma_levels * n), saturated to 0..255
//   depth    where there is a return (mm > 0): round(1000 z + 1000 depth_scale s(z) n), with
//            z in metres and s(z) = 0.0012 + 0.0019 (z - 0.4)^2 (the Kinect's structured light)
//   thermal  raw counts + round(thermal_sigma_counts * n), saturated to 0..65535
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include <nlohmann/json_fwd.hpp>
#include <opencv2/core/mat.hpp>

namespace decant::sensors {

struct SensorNoise {
  static constexpr int kModelVersion = 1;
  std::uint64_t seed = 0;
  double rgb_sigma_levels = 0.0;      // 0..64
  double depth_scale = 0.0;           // 0..10
  double thermal_sigma_counts = 0.0;  // 0..10000

  bool operator==(const SensorNoise& o) const {  // spelled out: roscpp code builds as C++17
    return seed == o.seed && rgb_sigma_levels == o.rgb_sigma_levels &&
           depth_scale == o.depth_scale && thermal_sigma_counts == o.thermal_sigma_counts;
  }
  // Throws InputError naming `where` and the field.
  void Validate(const std::string& where) const;
  nlohmann::json ToJson() const;
  // Refuses another model version with the version named.
  static SensorNoise FromJson(const nlohmann::json& j, const std::string& where);
};

// A simulated frame's images before its noise: the frame's own rgb, depth_mm and thermal are
// these with `noise` applied as frame `noise_frame` (SensorNoiseModel::Apply), bit for bit.
struct NoiseFreeImages {
  cv::Mat rgb, depth_mm, thermal;
  SensorNoise noise;
  int noise_frame = 0;
};

// The tables for one SensorNoise, made once (about 10 ms) and then applied to any number of
// frames. Thread-safe to apply.
class SensorNoiseModel {
 public:
  explicit SensorNoiseModel(const SensorNoise& noise);
  // One model shared by all who ask for the same noise (the last eight asked for are kept), so
  // readers of the same sequence make its tables once. Thread-safe.
  static std::shared_ptr<const SensorNoiseModel> Shared(const SensorNoise& noise);
  const SensorNoise& noise() const { return noise_; }

  // Adds frame `frame_index`'s noise in place to whichever images are given and not empty:
  // rgb CV_8UC3, depth_mm and thermal CV_16UC1.
  void Apply(int frame_index, cv::Mat* rgb, cv::Mat* depth_mm, cv::Mat* thermal) const;

 private:
  SensorNoise noise_;
  std::vector<float> normal_;          // the standard normal table
  std::vector<std::int16_t> rgb_;      // round(rgb_sigma_levels * n)
  std::vector<std::int32_t> thermal_;  // round(thermal_sigma_counts * n)
};

}  // namespace decant::sensors
