#include "decant/sim/sim_backend.h"

#include <chrono>
#include <cmath>
#include <mutex>
#include <thread>

#include "decant/base/error.h"
#include "decant/dataset/playback.h"

namespace decant::sim {

sensors::RigDescription DescribeRig(const World& world) {
  const dataset::SequenceMeta meta = world.Meta(0.0);
  sensors::RigDescription rig = dataset::RigOf(meta, ".");
  rig.source = "sim";
  rig.truth = meta.truth;
  rig.truth["container_id"] = meta.container_id;
  rig.truth["initial_volume_ml"] = meta.initial_volume_ml;
  rig.truth["source_container_id"] = meta.source_container_id;
  if (meta.seed) rig.truth["seed"] = *meta.seed;
  rig.sensor_noise = world.noise().noise();
  return rig;
}

// Time is the world's, in lock step; the wall clock's since start, in real time. Either jumps
// back when the fault says so.
class SimClock final : public Clock {
 public:
  SimClock(const World& world, const SimBackendOptions& options)
      : world_(world), options_(options) {}
  double Now() const override { return Now(0.0); }
  // The time on a stream that sees the jump `lead_s` sooner than the clock does.
  double Now(double lead_s) const {
    const auto& f = options_.faults;
    const double back =
        f.clock_back_s && world_.time_s() >= *f.clock_back_s - lead_s ? f.clock_back_by_s : 0;
    return (options_.real_time ? steady_.Now() : world_.time_s()) - back;
  }

 private:
  const World& world_;
  const SimBackendOptions& options_;
  SteadyClock steady_;
};

class SimBackend::Robot final : public robot::RobotInterface {
 public:
  Robot(World& world, const SimBackendOptions& options, const SimClock& clock)
      : world_(world), options_(options), clock_(clock) {}

  std::optional<robot::JointState> Wrist() const override {
    std::lock_guard lock(mutex_);
    if (Silent()) return last_state_;
    last_state_ = robot::JointState{world_.wrist_angle_rad(), world_.wrist_velocity_rad_s(),
                                    clock_.Now(options_.faults.clock_back_robot_lead_s)};
    return last_state_;
  }
  robot::RobotState State() const override {
    std::lock_guard lock(mutex_);
    if (Disabled()) {
      const bool error = options_.faults.robot_disabled_with_error;
      return {false, false, error, error ? "robot reports an error (simulated fault)" : ""};
    }
    return {enabled_, false, false, ""};
  }
  void SafeStop() override {
    std::lock_guard lock(mutex_);
    command_.reset();
  }
  double command_timeout_s() const override { return options_.command_timeout_s; }
  std::string name() const override { return "sim"; }

  // The velocity the wrist servos to over the next frame period.
  double ActiveCommand() {
    std::lock_guard lock(mutex_);
    if (!enabled_ || !command_ || Disabled()) return 0.0;
    if (world_.time_s() - command_->second > options_.command_timeout_s + 1e-9) return 0.0;
    return command_->first;
  }

 protected:
  bool DoEnable(double) override {
    std::lock_guard lock(mutex_);
    enabled_ = true;
    // Enabling again after the fault clears it, as an operator's enable does on Baxter.
    const auto& at = options_.faults.robot_disabled_s;
    if (at && world_.time_s() >= *at) re_enabled_ = true;
    return true;
  }
  void DoCommandWristVelocity(double v) override {
    std::lock_guard lock(mutex_);
    if (Silent()) return;
    command_ = {v, world_.time_s()};
  }
  void DoCommandWristPosition(double p) override {
    // A position command as Baxter's position mode would servo it: at most the joint's speed.
    std::lock_guard lock(mutex_);
    if (Silent()) return;
    command_ = {std::clamp(5.0 * (p - world_.wrist_angle_rad()), -4.0, 4.0), world_.time_s()};
  }

 private:
  bool Silent() const {
    const auto& f = options_.faults;
    const double t = world_.time_s();
    return f.robot_silent_s && t >= *f.robot_silent_s &&
           t < *f.robot_silent_s + f.robot_silent_for_s;
  }

  bool Disabled() const {
    const auto& at = options_.faults.robot_disabled_s;
    return at && world_.time_s() >= *at && !re_enabled_;
  }

  World& world_;
  const SimBackendOptions& options_;
  const SimClock& clock_;
  bool re_enabled_ = false;
  mutable std::mutex mutex_;
  mutable std::optional<robot::JointState> last_state_;
  std::optional<std::pair<double, double>> command_;  // velocity, when (world time)
  bool enabled_ = false;
};

class SimBackend::Source final : public sensors::FrameSource {
 public:
  Source(World& world, const SimBackendOptions& options, Robot*& robot)
      : world_(world),
        options_(options),
        robot_(robot),
        clock_(world, options),
        rig_(DescribeRig(world)) {
    if (!options.calibration.empty()) rig_.calibration = options.calibration;
  }

  const sensors::RigDescription& rig() const override { return rig_; }
  const Clock& clock() const override { return clock_; }
  const SimClock& sim_clock() const { return clock_; }
  std::string name() const override { return "sim"; }
  void Refill(double initial_ml) {
    std::lock_guard lock(refill_mutex_);
    refill_ = initial_ml;
  }

 protected:
  std::optional<sensors::Frame> DoNext(double timeout_s) override {
    {
      std::lock_guard lock(refill_mutex_);
      if (refill_) world_.Refill(*refill_);
      refill_.reset();
    }
    const auto& stop = options_.faults.frames_stop_s;
    if (started_) {
      if (stop && world_.time_s() >= *stop) {
        // The cameras are silent; the world (and the wrist) go on for the time waited.
        const int steps =
            std::max(1, static_cast<int>(std::ceil(timeout_s / world_.frame_period_s())));
        for (int i = 0; i < steps; ++i)
          Step();
        return std::nullopt;
      }
      Step();
    }
    started_ = true;
    return world_.Capture();
  }

 private:
  void Step() {
    if (options_.real_time) {
      next_wall_ += std::chrono::duration_cast<std::chrono::steady_clock::duration>(
          std::chrono::duration<double>(world_.frame_period_s()));
      std::this_thread::sleep_until(next_wall_);
    }
    world_.Advance(robot_->ActiveCommand());
  }

  World& world_;
  const SimBackendOptions& options_;
  Robot*& robot_;
  SimClock clock_;
  sensors::RigDescription rig_;
  bool started_ = false;
  std::mutex refill_mutex_;
  std::optional<double> refill_;
  std::chrono::steady_clock::time_point next_wall_ = std::chrono::steady_clock::now();
};

SimBackend::SimBackend(std::unique_ptr<World> world, const SimBackendOptions& options)
    : world_(std::move(world)), options_(options) {
  DECANT_DEMAND(world_ != nullptr);
  if (!(options_.command_timeout_s > 0.0))
    throw InputError("sim backend: command_timeout_s must be > 0");
  raw_robot_ = nullptr;
  source_ = std::make_unique<Source>(*world_, options_, raw_robot_);
  robot_ = std::make_unique<Robot>(*world_, options_, source_->sim_clock());
  raw_robot_ = robot_.get();
}

SimBackend::~SimBackend() = default;

sensors::FrameSource& SimBackend::frames() {
  return *source_;
}
robot::RobotInterface& SimBackend::robot() {
  return *robot_;
}
void SimBackend::Refill(double initial_ml) {
  source_->Refill(initial_ml);
}

}  // namespace decant::sim
