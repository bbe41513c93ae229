// The simulator behind the engine's two backend interfaces: a FrameSource (the three cameras) and
// a RobotInterface (Baxter's right wrist) on one World.
//
// Lock step (the default): each Next advances the world one frame period under the wrist command
// then current and renders; time is the simulation's, so a pour simulated slower than real time
// behaves exactly as it would live. Real time: the same, paced to the frame rate on the wall clock.
// Like Baxter, the simulated wrist holds still when the latest command is older than the command
// timeout.
//
// Faults, for tests and demonstrations: the cameras stop sending from some time on; the robot
// stops answering for a while (no joint states, commands ignored); the robot disables itself,
// with or without reporting an error, and stays so until enabled again; the clock jumps back.
#pragma once

#include <cstdint>
#include <memory>
#include <optional>
#include <string>

#include "decant/robot/robot_interface.h"
#include "decant/sensors/frame_source.h"
#include "decant/sim/world.h"

namespace decant::sim {

struct SimFaults {
  std::optional<double> frames_stop_s;     // no frames from this time on
  std::optional<double> robot_silent_s;    // the robot stops answering at this time ...
  double robot_silent_for_s = 1.0;         // ... for this long
  std::optional<double> robot_disabled_s;  // the robot disables itself at this time ...
  bool robot_disabled_with_error = false;  // ... reporting an error, as a fault would
  std::optional<double> clock_back_s;      // the clock jumps back at this time ...
  double clock_back_by_s = 5.0;            // ... by this much, ...
  // ... and the robot's stamps this much sooner: over ROS a joint state stamped after the jump
  // can arrive before the /clock message that makes it.
  double clock_back_robot_lead_s = 0.0;
};

struct SimBackendOptions {
  bool real_time = false;
  double command_timeout_s = 0.2;  // Baxter's default
  SimFaults faults;
  // A thermal-to-RGB calibration YAML for the rig to report (one solved from simulated
  // checkerboard views, say); empty: the simulated cameras' own geometry.
  std::string calibration;
};

class SimBackend {
 public:
  // Takes ownership of the world.
  SimBackend(std::unique_ptr<World> world, const SimBackendOptions& options = {});
  ~SimBackend();
  SimBackend(const SimBackend&) = delete;
  SimBackend& operator=(const SimBackend&) = delete;

  sensors::FrameSource& frames();
  robot::RobotInterface& robot();
  // World::Refill, done by the loop's thread at its next frame (the world is the loop's alone).
  // Thread-safe; for soak runs of many pours in one engine.
  void Refill(double initial_ml);
  // The world, for what only a simulator has (recording truth, the scene); never the estimator's.
  const World& world() const { return *world_; }

 private:
  class Source;
  class Robot;
  std::unique_ptr<World> world_;
  SimBackendOptions options_;
  std::unique_ptr<Source> source_;
  std::unique_ptr<Robot> robot_;
  Robot* raw_robot_ = nullptr;  // the source reads the robot's command
};

// The rig's description as a sequence records it (cameras, thermal scale, truth for evaluation).
sensors::RigDescription DescribeRig(const World& world);

}  // namespace decant::sim
