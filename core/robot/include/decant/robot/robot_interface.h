// The robot as the engine sees it: the wrist roll joint that pours (Baxter's right_w2), whether
// the robot is enabled and healthy, and a safe stop. Backends: the simulated robot (core/sim) and
// Baxter over ROS1 (ros::BaxterRobot, core/ros).
//
// Ownership: a robot is neither copied nor moved. Its owner (app/, a test) keeps it, and the
// engine holds a reference for its whole life; implementations own threads and subscriptions
// whose callbacks point back at them. States come back by value, copies of the latest.
//
// Commands are fire-and-forget: a backend forwards the latest one to the robot, which holds
// position when commands stop coming for longer than its command timeout (Baxter: 0.2 s). The
// engine therefore re-sends a command every control period, and a command is never older than
// one period.
#pragma once

#include <optional>
#include <string>

namespace decant::robot {

struct JointState {
  double position_rad = 0.0;
  double velocity_rad_s = 0.0;
  double stamp_s = 0.0;  // when it was measured, on the frame source's clock
};

struct RobotState {
  bool enabled = false;
  bool stopped = false;  // an e-stop is asserted
  bool error = false;
  std::string message;  // what the robot says, when it says something
};

class RobotInterface {
 public:
  RobotInterface() = default;
  virtual ~RobotInterface() = default;
  RobotInterface(const RobotInterface&) = delete;
  RobotInterface& operator=(const RobotInterface&) = delete;

  // Asks the robot to enable its motors and waits up to timeout_s; true when enabled.
  bool Enable(double timeout_s);
  // The wrist joint's latest state; nullopt before the first.
  virtual std::optional<JointState> Wrist() const = 0;
  virtual RobotState State() const = 0;
  // Throws InputError for a non-finite command.
  void CommandWristVelocity(double velocity_rad_s);
  void CommandWristPosition(double position_rad);
  // Stops all motion now (zero velocity, hold position).
  virtual void SafeStop() = 0;
  // Commands older than this are dropped by the robot.
  virtual double command_timeout_s() const = 0;
  virtual std::string name() const = 0;

 protected:
  virtual bool DoEnable(double timeout_s) = 0;
  virtual void DoCommandWristVelocity(double velocity_rad_s) = 0;
  virtual void DoCommandWristPosition(double position_rad) = 0;
};

}  // namespace decant::robot
