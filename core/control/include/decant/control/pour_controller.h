// The pour controllers: what the wrist does, given the volume estimate in the target.
//
// Both run the paper's sequence of phases. Pre-tilt: turn the source cup to 75 degrees from
// upright. Pouring: set the wrist's angular velocity from a PD law on the error
// (target - estimate, ml), with the paper's gains: proportional 0.01 pi/180 and derivative
// 0.2 pi/180 (rad/s per ml and per ml/s), integral 0. Returning: once the target is reached, or
// the pour's time limit (25 s) is up, or (when asked for) the estimate makes no progress, turn
// upright. Done: upright again.
//
//   paper:      stops when the estimate reaches the target.
//   predictive: the same PD law on the error the pour is heading for: what is already in the
//               air, what the estimator has not seen yet (its lag) and what still runs off the
//               lip while the cup turns upright are all about the current flow times a lead time,
//               so it stops when estimate + flow * lead_s reaches the target. The flow is the
//               slope of the estimate over the last 1.5 s, never the simulator's.
//
// Angles are the source cup's tilt from upright (rad); the engine maps them to the wrist joint.
#pragma once

#include <cmath>
#include <deque>
#include <memory>
#include <optional>
#include <string>

namespace decant::control {

enum class Phase { kPreTilt, kPouring, kReturning, kDone };
const char* ToString(Phase phase);

struct ControllerOptions {
  double pre_tilt_rad = 75.0 * M_PI / 180.0;          // (0, pi/2]
  double pre_tilt_speed_rad_s = 30.0 * M_PI / 180.0;  // (0, 4]
  double kp = 0.01 * M_PI / 180.0;                    // rad/s per ml of error; >= 0
  double kd = 0.2 * M_PI / 180.0;                     // rad/s per ml/s of error rate; >= 0
  double ki = 0.0;                                    // rad/s per ml*s; >= 0 (the paper: 0)
  // The time unit of the derivative term: the paper gives no unit, and its controller ran once per
  // 30 Hz frame. Per frame (1/30 s, the default) the error's change from one frame to the next is
  // what kd multiplies. Per second (1.0) the PD law settles at a pour rate of (kp / kd) * error =
  // 0.05/s * error, a 20 s time constant, which cannot pour 100-300 ml within the 25 s limit.
  double derivative_unit_s = 1.0 / 30.0;              // (0, 10]
  double max_pour_speed_rad_s = 15.0 * M_PI / 180.0;  // |PD output| limit; (0, 4]
  double max_tilt_rad = 130.0 * M_PI / 180.0;         // never tilt further; (pre_tilt, pi]
  double return_speed_rad_s = 60.0 * M_PI / 180.0;    // (0, 4]
  double max_duration_s = 25.0;                       // the pour's time limit; (0, 600]
  double rate_time_constant_s = 0.4;  // low-pass on the estimate's rate of change; [0, 10]
  double lead_s = 1.1;  // predictive only: flow * lead_s is still to come; [0, kMaxLeadS]
  static constexpr double kMaxLeadS = 10.0;
  // Predictive only: the flow is the least-squares slope of the estimate over this window, which
  // the bin-sized steps of the estimate do not throw about as they do a frame-to-frame rate.
  double flow_window_s = 1.5;                         // (0, 10]
  double upright_tolerance_rad = 1.0 * M_PI / 180.0;  // done within this of upright; (0, 0.2]
  // Both: aim this far short of the target (a learned StopModel's offset, for what is still to
  // come once the stop is decided); [-100, 100] ml, 0: the paper's.
  double stop_offset_ml = 0.0;
  // Both: a pour that makes no progress stops. Once the estimate has risen stall_after_rise_ml
  // since pouring began (liquid has started to arrive), if over the last stall_window_s it has
  // climbed less than stall_min_rise_ml above everything it read before, while the cup tilted
  // at least stall_min_tilt_rad further, the pour stops and turns upright (StopCause::kNoProgress):
  // either the source is empty or the estimator no longer sees what arrives (a colour network
  // saturates near a container's top). Without it the PD law tilts on to the time limit and
  // empties the source. An optional tilt condition (off by default: on seeds 8 and 9 it only
  // delayed the stops) asks that the cup also tilted that much further over the window.
  // stall_window_s = 0 turns it off (the paper's controllers have no such rule;
  // engine::DefaultNoProgressS gives it to the colour estimators).
  double stall_window_s = 0.0;        // [0, 30]
  double stall_min_rise_ml = 30.0;    // > 0
  double stall_after_rise_ml = 80.0;  // >= 0
  double stall_min_tilt_rad = 0.0;    // >= 0

  void Validate() const;  // throws InputError naming the field
};

// Why a pour stopped, for code to branch on (ControllerOutput::stop_reason says it in words): the
// controller's own two reasons, or the cause it was aborted with.
enum class StopCause {
  kNone,           // still pouring
  kTargetReached,  // the controller's stop rule
  kTimeLimit,      // the controller's max_duration_s
  kNoProgress,     // the controller's stall rule (ControllerOptions::stall_window_s)
  kOperator,       // a stop command
  kEmergencyStop,  // an emergency stop command
  kSafety,         // the safety supervisor (estimate lost, a camera or the robot silent, ...)
  kRobotLost,      // the robot could not be moved for EngineOptions::robot_lost_s
  kRecording,      // the recording could not go on (a full disk, say)
  kFault,          // anything else that went wrong in the loop, or the pour could not start
  kEngineStopped,  // the engine was stopped with a pour under way
};
// "none", "target reached", "time limit", "no progress", "operator stop", "emergency stop",
// "safety", "robot lost", "recording", "fault", "engine stopped"
const char* ToString(StopCause cause);

struct ControllerInput {
  double time_s = 0.0;       // since the pour started
  double tilt_rad = 0.0;     // the cup's, from the joint encoder
  double estimate_ml = 0.0;  // the estimator's volume in the target
  double target_ml = 0.0;    // may change during a pour
};

struct ControllerOutput {
  double tilt_velocity_rad_s = 0.0;  // the command
  Phase phase = Phase::kPreTilt;
  double error_ml = 0.0;                    // what the PD law saw
  double estimate_rate_ml_s = 0.0;          // filtered d(estimate)/dt
  double flow_ml_s = 0.0;                   // the estimate's slope over flow_window_s
  double predicted_ml = 0.0;                // what the target will hold if the pour stopped now
  std::string stop_reason;                  // set from the moment it starts returning
  StopCause stop_cause = StopCause::kNone;  // likewise
};

class PourController {
 public:
  explicit PourController(const ControllerOptions& options);
  virtual ~PourController() = default;
  PourController(const PourController&) = delete;
  PourController& operator=(const PourController&) = delete;

  // One control period. Inputs must be finite (a lost estimate goes to the safety supervisor,
  // which calls Abort instead).
  ControllerOutput Step(const ControllerInput& input);
  // Stops pouring and turns upright from the next Step on; `reason` and `cause` become
  // stop_reason and stop_cause.
  void Abort(StopCause cause, const std::string& reason);
  Phase phase() const { return phase_; }
  const ControllerOptions& options() const { return options_; }
  virtual std::string name() const = 0;

 protected:
  // The volume the pour is heading for if it stopped now, from the estimate and its rate.
  virtual double Predicted(double estimate_ml, double flow_ml_s) const = 0;

 private:
  ControllerOptions options_;
  Phase phase_ = Phase::kPreTilt;
  std::string stop_reason_;
  StopCause stop_cause_ = StopCause::kNone;
  double last_time_s_ = 0.0;
  double last_estimate_ml_ = 0.0;
  double rate_ml_s_ = 0.0;
  std::deque<std::pair<double, double>> window_;  // (time, estimate) over flow_window_s
  // The stall rule: (time, estimate, tilt) over stall_window_s while pouring, the most the
  // estimate read before that window, the sample that left it last, and the first pouring estimate.
  struct Sample {
    double time_s, estimate_ml, tilt_rad;
  };
  std::deque<Sample> stall_window_;
  std::optional<Sample> before_window_;
  double max_before_window_ml_ = -1e300;
  std::optional<double> pour_start_ml_;
  // The stall rule's reason when it fires now ("" when it does not); keeps its window.
  std::string CheckProgress(const ControllerInput& in);
  double integral_ = 0.0;
  bool has_last_ = false;
};

// "paper" or "predictive"; throws InputError otherwise or for invalid options.
std::unique_ptr<PourController> MakeController(const std::string& name,
                                               const ControllerOptions& options = {});

}  // namespace decant::control
