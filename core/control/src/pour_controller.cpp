#include "decant/control/pour_controller.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "decant/base/error.h"

namespace decant::control {
namespace {

void Require(bool ok, const std::string& field, double value, const std::string& expected) {
  if (!ok) {
    throw InputError("controller option " + field + " = " + std::to_string(value) + ": expected " +
                     expected);
  }
}

// Velocity that moves `tilt` to `goal` at no more than `speed`, slowing over the last degrees so
// that the joint's lag does not overshoot.
double Toward(double tilt, double goal, double speed) {
  constexpr double kGain = 5.0;  // 1/s
  return std::clamp(kGain * (goal - tilt), -speed, speed);
}

class PaperController final : public PourController {
 public:
  using PourController::PourController;
  std::string name() const override { return "paper"; }

 protected:
  double Predicted(double estimate_ml, double) const override { return estimate_ml; }
};

class PredictiveController final : public PourController {
 public:
  using PourController::PourController;
  std::string name() const override { return "predictive"; }

 protected:
  double Predicted(double estimate_ml, double flow_ml_s) const override {
    return estimate_ml + std::max(flow_ml_s, 0.0) * options().lead_s;
  }
};

}  // namespace

const char* ToString(Phase phase) {
  switch (phase) {
    case Phase::kPreTilt:
      return "pre-tilt";
    case Phase::kPouring:
      return "pouring";
    case Phase::kReturning:
      return "returning";
    case Phase::kDone:
      return "done";
  }
  return "?";
}

void ControllerOptions::Validate() const {
  constexpr double kMaxSpeed = 4.0;  // Baxter's wrist roll, rad/s
  Require(pre_tilt_rad > 0.0 && pre_tilt_rad <= M_PI / 2, "pre_tilt_rad", pre_tilt_rad,
          "(0, pi/2]");
  Require(pre_tilt_speed_rad_s > 0.0 && pre_tilt_speed_rad_s <= kMaxSpeed, "pre_tilt_speed_rad_s",
          pre_tilt_speed_rad_s, "(0, 4]");
  Require(kp >= 0.0 && std::isfinite(kp), "kp", kp, ">= 0");
  Require(kd >= 0.0 && std::isfinite(kd), "kd", kd, ">= 0");
  Require(ki >= 0.0 && std::isfinite(ki), "ki", ki, ">= 0");
  Require(derivative_unit_s > 0.0 && derivative_unit_s <= 10.0, "derivative_unit_s",
          derivative_unit_s, "(0, 10]");
  Require(max_pour_speed_rad_s > 0.0 && max_pour_speed_rad_s <= kMaxSpeed, "max_pour_speed_rad_s",
          max_pour_speed_rad_s, "(0, 4]");
  Require(max_tilt_rad > pre_tilt_rad && max_tilt_rad <= M_PI, "max_tilt_rad", max_tilt_rad,
          "(pre_tilt_rad, pi]");
  Require(return_speed_rad_s > 0.0 && return_speed_rad_s <= kMaxSpeed, "return_speed_rad_s",
          return_speed_rad_s, "(0, 4]");
  Require(max_duration_s > 0.0 && max_duration_s <= 600.0, "max_duration_s", max_duration_s,
          "(0, 600]");
  Require(rate_time_constant_s >= 0.0 && rate_time_constant_s <= 10.0, "rate_time_constant_s",
          rate_time_constant_s, "[0, 10]");
  Require(lead_s >= 0.0 && lead_s <= kMaxLeadS, "lead_s", lead_s, "[0, 10]");
  Require(flow_window_s > 0.0 && flow_window_s <= 10.0, "flow_window_s", flow_window_s, "(0, 10]");
  Require(std::abs(stop_offset_ml) <= 100.0, "stop_offset_ml", stop_offset_ml, "[-100, 100]");
  Require(stall_window_s >= 0.0 && stall_window_s <= 30.0, "stall_window_s", stall_window_s,
          "[0, 30]");
  Require(stall_min_rise_ml > 0.0 && std::isfinite(stall_min_rise_ml), "stall_min_rise_ml",
          stall_min_rise_ml, "> 0");
  Require(stall_after_rise_ml >= 0.0 && std::isfinite(stall_after_rise_ml), "stall_after_rise_ml",
          stall_after_rise_ml, ">= 0");
  Require(stall_min_tilt_rad >= 0.0 && std::isfinite(stall_min_tilt_rad), "stall_min_tilt_rad",
          stall_min_tilt_rad, ">= 0");
  Require(upright_tolerance_rad > 0.0 && upright_tolerance_rad <= 0.2, "upright_tolerance_rad",
          upright_tolerance_rad, "(0, 0.2]");
}

PourController::PourController(const ControllerOptions& options) : options_(options) {
  options_.Validate();
}

const char* ToString(StopCause cause) {
  switch (cause) {
    case StopCause::kNone:
      return "none";
    case StopCause::kTargetReached:
      return "target reached";
    case StopCause::kTimeLimit:
      return "time limit";
    case StopCause::kNoProgress:
      return "no progress";
    case StopCause::kOperator:
      return "operator stop";
    case StopCause::kEmergencyStop:
      return "emergency stop";
    case StopCause::kSafety:
      return "safety";
    case StopCause::kRobotLost:
      return "robot lost";
    case StopCause::kRecording:
      return "recording";
    case StopCause::kFault:
      return "fault";
    case StopCause::kEngineStopped:
      return "engine stopped";
  }
  return "?";
}

void PourController::Abort(StopCause cause, const std::string& reason) {
  if (phase_ == Phase::kReturning || phase_ == Phase::kDone) return;
  phase_ = Phase::kReturning;
  stop_reason_ = reason;
  stop_cause_ = cause;
}

std::string PourController::CheckProgress(const ControllerInput& in) {
  const ControllerOptions& o = options_;
  if (o.stall_window_s <= 0.0 || phase_ != Phase::kPouring) return "";
  if (!pour_start_ml_) pour_start_ml_ = in.estimate_ml;
  stall_window_.push_back({in.time_s, in.estimate_ml, in.tilt_rad});
  while (!stall_window_.empty() && stall_window_.front().time_s <= in.time_s - o.stall_window_s) {
    before_window_ = stall_window_.front();
    max_before_window_ml_ = std::max(max_before_window_ml_, before_window_->estimate_ml);
    stall_window_.pop_front();
  }
  if (!before_window_) return "";  // not yet a whole window of pouring
  double recent_ml = -1e300;
  for (const Sample& s : stall_window_)
    recent_ml = std::max(recent_ml, s.estimate_ml);
  const double peak_ml = std::max(recent_ml, max_before_window_ml_);
  if (peak_ml - *pour_start_ml_ < o.stall_after_rise_ml) return "";  // nothing has arrived yet
  const double rise_ml = recent_ml - max_before_window_ml_;
  const double tilted_rad = in.tilt_rad - before_window_->tilt_rad;
  if (rise_ml >= o.stall_min_rise_ml || tilted_rad < o.stall_min_tilt_rad) return "";
  char reason[200];
  std::snprintf(reason, sizeof reason,
                "no progress: the estimate rose %.0f ml in %.1f s while the cup tilted %.1f "
                "degrees further (the source empty, or the estimator not seeing the liquid)",
                std::max(rise_ml, 0.0), o.stall_window_s, tilted_rad * 180.0 / M_PI);
  return reason;
}

ControllerOutput PourController::Step(const ControllerInput& in) {
  DECANT_DEMAND(std::isfinite(in.time_s) && std::isfinite(in.tilt_rad) &&
                std::isfinite(in.estimate_ml) && std::isfinite(in.target_ml));
  const ControllerOptions& o = options_;
  // The estimate's rate of change, low-pass filtered: the estimate moves in bin-sized steps.
  if (has_last_ && in.time_s > last_time_s_) {
    const double dt = in.time_s - last_time_s_;
    const double raw = (in.estimate_ml - last_estimate_ml_) / dt;
    const double blend =
        o.rate_time_constant_s > 0.0 ? 1.0 - std::exp(-dt / o.rate_time_constant_s) : 1.0;
    rate_ml_s_ += (raw - rate_ml_s_) * blend;
  }
  const double dt = has_last_ ? std::max(in.time_s - last_time_s_, 0.0) : 0.0;
  has_last_ = true;
  last_time_s_ = in.time_s;
  last_estimate_ml_ = in.estimate_ml;

  // The estimate's slope over the window, by least squares.
  window_.emplace_back(in.time_s, in.estimate_ml);
  while (window_.size() > 2 && in.time_s - window_.front().first > o.flow_window_s)
    window_.pop_front();
  double flow = 0.0;
  if (window_.size() >= 3) {
    double st = 0, sv = 0, stt = 0, stv = 0;
    for (const auto& [t, v] : window_) {
      st += t;
      sv += v;
      stt += t * t;
      stv += t * v;
    }
    const double n = static_cast<double>(window_.size());
    const double denominator = n * stt - st * st;
    if (denominator > 1e-12) flow = (n * stv - st * sv) / denominator;
  }

  ControllerOutput out;
  out.estimate_rate_ml_s = rate_ml_s_;
  out.flow_ml_s = flow;
  out.predicted_ml = Predicted(in.estimate_ml, flow);
  out.error_ml = in.target_ml - o.stop_offset_ml - out.predicted_ml;
  if (phase_ == Phase::kPreTilt || phase_ == Phase::kPouring) {
    if (out.error_ml <= 0.0) {
      Abort(StopCause::kTargetReached, ToString(StopCause::kTargetReached));
    } else if (in.time_s >= o.max_duration_s) {
      Abort(StopCause::kTimeLimit, ToString(StopCause::kTimeLimit));
    } else if (const std::string stalled = CheckProgress(in); !stalled.empty()) {
      Abort(StopCause::kNoProgress, stalled);
    }
  }
  if (phase_ == Phase::kPreTilt) {
    out.tilt_velocity_rad_s = Toward(in.tilt_rad, o.pre_tilt_rad, o.pre_tilt_speed_rad_s);
    if (std::abs(in.tilt_rad - o.pre_tilt_rad) < 0.5 * M_PI / 180.0) phase_ = Phase::kPouring;
  } else if (phase_ == Phase::kPouring) {
    // d(error)/dt on the measurement (-rate), so that a change of target does not kick.
    integral_ += out.error_ml * dt;
    const double w =
        o.kp * out.error_ml - o.kd * rate_ml_s_ * o.derivative_unit_s + o.ki * integral_;
    out.tilt_velocity_rad_s = std::clamp(w, -o.max_pour_speed_rad_s, o.max_pour_speed_rad_s);
    if (in.tilt_rad >= o.max_tilt_rad)
      out.tilt_velocity_rad_s = std::min(out.tilt_velocity_rad_s, 0.0);
    if (in.tilt_rad <= 0.0) out.tilt_velocity_rad_s = std::max(out.tilt_velocity_rad_s, 0.0);
  }
  if (phase_ == Phase::kReturning) {
    out.tilt_velocity_rad_s = Toward(in.tilt_rad, 0.0, o.return_speed_rad_s);
    if (std::abs(in.tilt_rad) < o.upright_tolerance_rad) phase_ = Phase::kDone;
  }
  if (phase_ == Phase::kDone) {
    // Held upright: a robot carries its last command on until the next one or its own timeout
    // (0.2 s on Baxter), so a late command or a stale joint reading can take the cup past
    // upright after the return; brought back, it is upright when the recording ends.
    out.tilt_velocity_rad_s = std::abs(in.tilt_rad) < o.upright_tolerance_rad
                                  ? 0.0
                                  : Toward(in.tilt_rad, 0.0, o.return_speed_rad_s);
  }
  out.phase = phase_;
  out.stop_reason = stop_reason_;
  out.stop_cause = stop_cause_;
  return out;
}

std::unique_ptr<PourController> MakeController(const std::string& name,
                                               const ControllerOptions& options) {
  if (name == "paper") return std::make_unique<PaperController>(options);
  if (name == "predictive") return std::make_unique<PredictiveController>(options);
  throw InputError("controller '" + name + "': expected 'paper' or 'predictive'");
}

}  // namespace decant::control
