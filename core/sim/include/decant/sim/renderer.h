// The simulator's cameras: RGB with registered depth (the Xtion) and thermal, rendered by CPU
// ray casting (Embree through decant::raycast), headless and deterministic: the same state and
// seed give the same images, bit for bit. The images are noise-free: sensor noise is added after,
// by sensors::SensorNoiseModel (see World::Capture).
//
// The static world (table, target container, and which pixels look into the target's cavity)
// is traced and shaded once per camera; each frame re-traces only the screen boxes of what moves
// (the source cup, in its own frame against a scene built once, and the stream), and finds the
// target's liquid surface per pixel from the cached rays: a ray that enters the cavity sees liquid
// where it crosses the surface's plane before it meets the container, exactly the test the paper's
// model-based observation makes.
#pragma once

#include <cstdint>
#include <memory>
#include <vector>

#include <Eigen/Core>
#include <opencv2/core/mat.hpp>

#include "decant/geometry/container.h"
#include "decant/sim/config.h"
#include "decant/sim/rig.h"

namespace decant::sim {

struct StreamPoint {
  Eigen::Vector3d p_W;
  double radius_m;
};

// What the renderer needs of the world at one instant.
struct RenderState {
  int frame_index = 0;
  double time_s = 0.0;
  Eigen::Isometry3d X_WS = Eigen::Isometry3d::Identity();
  double target_ml = 0.0;
  double target_surface_z_W = 0.0;
  double target_temperature_c = 22.0;
  double source_temperature_c = 22.0;
  double wetted_height_m = 0.0;  // frame R
  double flow_ml_s = 0.0;
  std::vector<std::vector<StreamPoint>> stream;  // polylines, each from its top down
};

struct RenderedImages {  // noise-free
  cv::Mat rgb;           // CV_8UC3 BGR
  cv::Mat depth_mm;      // CV_16UC1
  cv::Mat thermal;       // CV_16UC1, counts of 0.01 K
  cv::Mat truth_mask;    // CV_8UC1, 255 = liquid visible in RGB
};

class Renderer {
 public:
  Renderer(const SimConfig& config, const Rig& rig, const SceneSample& sample,
           const geometry::Container& target, const geometry::Container& source,
           std::uint64_t seed);
  ~Renderer();
  Renderer(const Renderer&) = delete;
  Renderer& operator=(const Renderer&) = delete;

  // Not reentrant: one Render at a time per Renderer.
  RenderedImages Render(const RenderState& state) const;

  // Truth for localisation: RGB pixels that see into the target's cavity (255), that see the
  // target's outside (128), or neither (0).
  cv::Mat TargetRegions() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// Thermal counts per kelvin in rendered thermal images (raw = kelvin / kThermalKelvinPerCount).
inline constexpr double kThermalKelvinPerCount = 0.01;

}  // namespace decant::sim
