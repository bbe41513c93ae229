#include "decant/control/safety.h"

#include <algorithm>
#include <cmath>

#include "decant/base/error.h"
#include "decant/base/number_format.h"

namespace decant::control {
namespace {

std::string Fixed(double v, int digits = 2) {
  return decant::Fixed(v, digits);
}

void Require(bool ok, const std::string& field, double value, const std::string& expected) {
  if (!ok) {
    throw InputError("safety option " + field + " = " + std::to_string(value) + ": expected " +
                     expected);
  }
}

}  // namespace

void SafetyOptions::Validate() const {
  Require(frame_timeout_s > 0.0 && frame_timeout_s <= 10.0, "frame_timeout_s", frame_timeout_s,
          "(0, 10]");
  Require(max_spread_ml > 0.0, "max_spread_ml", max_spread_ml, "> 0");
  Require(joint_lower_rad < joint_upper_rad, "joint_lower_rad", joint_lower_rad,
          "< joint_upper_rad");
  Require(joint_margin_rad >= 0.0 && 2 * joint_margin_rad < joint_upper_rad - joint_lower_rad,
          "joint_margin_rad", joint_margin_rad, ">= 0 and less than half the joint's range");
  Require(joint_velocity_limit_rad_s > 0.0 && joint_velocity_limit_rad_s <= 10.0,
          "joint_velocity_limit_rad_s", joint_velocity_limit_rad_s, "(0, 10]");
  Require(joint_state_timeout_s > 0.0, "joint_state_timeout_s", joint_state_timeout_s, "> 0");
}

SafetySupervisor::SafetySupervisor(const SafetyOptions& options) : options_(options) {
  options_.Validate();
}

SafetyVerdict SafetySupervisor::Check(const SafetyInput& in) const {
  SafetyVerdict v;
  auto stop = [&v](std::string reason, bool unreachable = false) {
    v.stop = true;
    v.robot_unreachable = unreachable;
    v.reason = std::move(reason);
    return v;
  };
  if (!in.robot_fault.empty()) return stop("robot fault: " + in.robot_fault, true);
  if (!in.robot_enabled) return stop("robot disabled", true);
  // Under 10 ms back is a clock's jitter; the engine's own time line absorbs it.
  if (in.clock_back_s > 0.01)
    return stop("the clock jumped back " + Fixed(in.clock_back_s) +
                " s (a bag's clock that looped, or a restarted simulator?)");
  if (!in.joint_state_s || in.now_s - *in.joint_state_s > options_.joint_state_timeout_s) {
    return stop(in.joint_state_s ? "robot stopped answering (no joint state for " +
                                       Fixed(in.now_s - *in.joint_state_s) + " s)"
                                 : "robot stopped answering (no joint state yet)",
                true);
  }
  if (!in.last_frame_s || in.now_s - *in.last_frame_s > options_.frame_timeout_s) {
    return stop(in.last_frame_s
                    ? "frames stopped (none for " + Fixed(in.now_s - *in.last_frame_s) + " s)"
                    : "frames stopped (none yet)");
  }
  if (!in.estimate_valid || !std::isfinite(in.estimate_ml) || !std::isfinite(in.spread_ml))
    return stop("estimate lost");
  if (in.spread_ml > options_.max_spread_ml) {
    return stop("estimate too uncertain (spread " + Fixed(in.spread_ml, 1) + " ml > " +
                Fixed(options_.max_spread_ml, 1) + " ml)");
  }
  return v;
}

double SafetySupervisor::Limit(double joint_rad, double velocity, double horizon_s) const {
  const SafetyOptions& o = options_;
  if (!std::isfinite(velocity) || !std::isfinite(joint_rad)) return 0.0;
  velocity = std::clamp(velocity, -o.joint_velocity_limit_rad_s, o.joint_velocity_limit_rad_s);
  const double upper = o.joint_upper_rad - o.joint_margin_rad;
  const double lower = o.joint_lower_rad + o.joint_margin_rad;
  const double h = std::max(horizon_s, 1e-3);
  if (velocity > 0.0) velocity = std::min(velocity, std::max(0.0, (upper - joint_rad) / h));
  if (velocity < 0.0) velocity = std::max(velocity, std::min(0.0, (lower - joint_rad) / h));
  return velocity;
}

}  // namespace decant::control
