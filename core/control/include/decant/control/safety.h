// The safety supervisor: always on, whatever the controller. Each control period it checks what
// the loop knows (when the last frame came, whether the estimate is usable, whether the robot's
// joint state is fresh and the robot is enabled, whether the clock went back) and says whether
// the pour must stop, and why;
// and it limits every wrist command to the joint's position and velocity limits.
//
// Stopping means: stop pouring and turn the cup upright (the controller's Abort). When the robot
// itself has stopped answering, nothing can turn it; the engine then asks for a safe stop.
#pragma once

#include <optional>
#include <string>

namespace decant::control {

struct SafetyOptions {
  double frame_timeout_s = 0.5;     // no camera frame for this long stops the pour; (0, 10]
  double max_spread_ml = 60.0;      // an estimate spread (half the 25-75 % range) above; > 0
  double joint_lower_rad = -3.059;  // Baxter's right_w2
  double joint_upper_rad = 3.059;
  double joint_margin_rad = 0.05;           // stay this far inside the limits; >= 0
  double joint_velocity_limit_rad_s = 4.0;  // (0, 10]
  double joint_state_timeout_s = 0.3;       // joint states older than this: not answering; > 0

  void Validate() const;  // throws InputError naming the field
};

struct SafetyInput {
  double now_s = 0.0;                  // the loop's clock
  std::optional<double> last_frame_s;  // when the last frame arrived (none yet: nullopt)
  bool estimate_valid = false;
  double estimate_ml = 0.0;
  double spread_ml = 0.0;
  std::optional<double> joint_state_s;  // when the robot last reported its joint state
  bool robot_enabled = true;
  std::string robot_fault;  // non-empty when the robot reports an error or an e-stop
  // How far the loop's clock went back since the last check (a bag's clock that loops, a
  // simulator restarted): the times the loop has compared no longer mean what they did.
  double clock_back_s = 0.0;
};

struct SafetyVerdict {
  bool stop = false;
  bool robot_unreachable = false;  // turning upright is impossible: ask for a safe stop
  std::string reason;
};

class SafetySupervisor {
 public:
  explicit SafetySupervisor(const SafetyOptions& options);

  // Whether a pour in progress must stop now, and why ("" when it may go on).
  SafetyVerdict Check(const SafetyInput& input) const;
  // The command made safe: within the velocity limit, and slowing so that over `horizon_s` the
  // joint stays inside its position limits less the margin. Non-finite commands become 0.
  double Limit(double joint_rad, double velocity_rad_s, double horizon_s) const;
  const SafetyOptions& options() const { return options_; }

 private:
  SafetyOptions options_;
};

}  // namespace decant::control
