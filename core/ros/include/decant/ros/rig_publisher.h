// The rig's side of the ROS topics: what a Baxter and its cameras publish (images, joint states,
// robot state, a scale under the target, and /clock when simulating), and the commands they take
// (joint commands, enable). decant-sim-node puts the simulator behind it, so that the ROS backends
// are exercised over real topics. No ROS header here: users stay C++20.
#pragma once

#include <memory>
#include <optional>
#include <string>

#include "decant/ros/ros_backend.h"
#include "decant/sensors/frame.h"

namespace decant::ros_backend {

struct WristCommand {
  int mode = 2;  // baxter_core_msgs/JointCommand: 1 position, 2 velocity
  double value = 0.0;
  double received_s = 0.0;  // on the publisher's time line (see Now)
};

class RigPublisher {
 public:
  // `rig_json` is set as the rig parameter. With publish_clock, /use_sim_time is set and /clock
  // follows the times given to PublishClock.
  RigPublisher(const RosTopics& topics, const std::string& rig_json, bool publish_clock,
               const std::string& joint = "right_w2");
  ~RigPublisher();
  RigPublisher(const RigPublisher&) = delete;
  RigPublisher& operator=(const RigPublisher&) = delete;

  void PublishClock(double t_s);
  // The frame's three images with one stamp (the thermal image left out when !with_thermal, as a
  // stalled thermal camera would), and its scale reading when it has one.
  void PublishFrame(const sensors::Frame& frame, double stamp_s, bool with_thermal = true);
  void PublishJointState(double position_rad, double velocity_rad_s, double stamp_s);
  void PublishRobotState(bool enabled, bool error = false);
  // The latest joint command for the joint, stamped with the time last given to PublishClock.
  std::optional<WristCommand> LatestCommand() const;
  bool enable_requested() const;
  int subscribers_to_images() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace decant::ros_backend
