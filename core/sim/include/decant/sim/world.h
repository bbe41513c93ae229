// The simulated rig as a whole: Baxter's wrist roll joint, the liquid, and the three cameras.
// It looks to the rest of Decant exactly like the real rig: frames in, wrist commands out. Its
// state (the truth) reaches evaluation only through recorded sequences.
#pragma once

#include <cstdint>
#include <memory>
#include <optional>
#include <random>

#include "decant/dataset/sequence.h"
#include "decant/geometry/container.h"
#include "decant/sensors/frame.h"
#include "decant/sensors/noise.h"
#include "decant/sim/config.h"
#include "decant/sim/pour_physics.h"
#include "decant/sim/renderer.h"
#include "decant/sim/rig.h"

namespace decant::sim {

class World {
 public:
  // Throws InputError for an initial volume the source cannot hold upright, or a bad config.
  World(const SimConfig& config, geometry::Container target, geometry::Container source,
        double initial_ml, std::uint64_t seed);
  ~World();
  World(const World&) = delete;
  World& operator=(const World&) = delete;

  // The current instant as the cameras and the joint encoder see it, with the truth attached
  // (truth fields are for recording; Decant's estimators never read them), and the images
  // before their noise (Frame::noise_free), for a recording to store.
  sensors::Frame Capture() const;
  // The same frame before sensor noise (as the cameras would see it without noise); Capture()
  // is this with noise().Apply. A simulated recording stores these and names the noise.
  sensors::Frame CaptureNoiseFree() const;
  const sensors::SensorNoiseModel& noise() const { return *noise_; }
  // CaptureNoiseFree in two halves, so that the world can advance while a frame renders:
  // Now() takes the instant (cheap; in frame order), Render draws it (noise-free, one at a time,
  // from any thread, while the world goes on).
  struct Instant {
    RenderState render;
    sensors::Frame frame;  // without its images
  };
  Instant Now() const;
  sensors::Frame Render(Instant now) const;
  // Advances one frame period with the wrist joint servoing to this velocity (rad/s), clamped to
  // the joint's velocity and position limits.
  void Advance(double wrist_velocity_command_rad_s);
  // The next pour on the same scene: the source cup refilled to `initial_ml`, the target emptied,
  // nothing in flight. Time goes on. For soak runs of many pours in one engine.
  void Refill(double initial_ml);

  int frame_index() const { return frame_index_; }
  double time_s() const { return frame_index_ / config_.rig.frame_rate_hz; }
  double frame_period_s() const { return 1.0 / config_.rig.frame_rate_hz; }
  double wrist_angle_rad() const { return joint_rad_; }
  double wrist_velocity_rad_s() const { return joint_velocity_; }
  double tilt_rad() const { return rig_.TiltForJoint(joint_rad_); }
  const PourState& truth() const { return physics_->state(); }
  const PourPhysics& physics() const { return *physics_; }
  const Rig& rig() const { return rig_; }
  const SceneSample& sample() const { return sample_; }
  const SimConfig& config() const { return config_; }
  const geometry::Container& target() const { return target_; }
  const geometry::Container& source() const { return source_; }
  // Target regions in RGB pixels (see Renderer::TargetRegions).
  cv::Mat TargetRegions() const { return renderer_->TargetRegions(); }
  // True when the target has been still for a second: a scale under it would read steady.
  bool TargetAtRest() const;

  // The sequence metadata for a recording of this world.
  dataset::SequenceMeta Meta(double target_ml) const;

 private:
  RenderState MakeRenderState() const;

  SimConfig config_;
  geometry::Container target_;
  geometry::Container source_;
  std::uint64_t seed_;
  SceneSample sample_;
  Rig rig_;
  std::unique_ptr<PourPhysics> physics_;
  PourParameters physics_parameters_;
  std::unique_ptr<Renderer> renderer_;
  std::shared_ptr<const sensors::SensorNoiseModel> noise_;
  double joint_rad_ = 0.0;
  double joint_velocity_ = 0.0;
  int frame_index_ = 0;
  mutable std::mt19937_64 scale_rng_;
};

}  // namespace decant::sim
