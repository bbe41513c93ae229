#include "support/backend_doubles.h"

#include <algorithm>
#include <cmath>

#include <opencv2/core.hpp>

namespace decant::testing {

FakeRobot::FakeRobot(ManualClock& clock, FakeRobotOptions options)
    : clock_(clock), options_(std::move(options)), position_rad_(options_.start_rad) {}

void FakeRobot::Step(double dt_s, bool advance_clock) {
  if (advance_clock) clock_.Advance(dt_s);
  double command = 0.0;
  const bool fresh = active_ && clock_.Now() - active_->at_s <= options_.command_timeout_s + 1e-9;
  if (enabled_ && !fault_ && fresh) {
    command = active_->kind == Command::Kind::kVelocity
                  ? active_->value
                  : options_.position_gain_per_s * (active_->value - position_rad_);
  }
  velocity_rad_s_ = std::clamp(command, -options_.max_speed_rad_s, options_.max_speed_rad_s);
  position_rad_ += velocity_rad_s_ * dt_s;
  if (position_rad_ <= options_.min_rad || position_rad_ >= options_.max_rad) {
    position_rad_ = std::clamp(position_rad_, options_.min_rad, options_.max_rad);
    velocity_rad_s_ = 0.0;
  }
}

void FakeRobot::Disable(bool error, const std::string& message) {
  fault_ = robot::RobotState{false, !error, error, message};
  active_.reset();
}

std::optional<robot::JointState> FakeRobot::Wrist() const {
  if (!silent_) last_state_ = robot::JointState{position_rad_, velocity_rad_s_, clock_.Now()};
  return last_state_;
}

robot::RobotState FakeRobot::State() const {
  if (fault_) return *fault_;
  return {enabled_, false, false, ""};
}

void FakeRobot::SafeStop() {
  ++safe_stops_;
  active_.reset();
  velocity_rad_s_ = 0.0;
}

bool FakeRobot::DoEnable(double) {
  ++enable_calls_;
  if (!options_.enables) return false;
  fault_.reset();
  enabled_ = true;
  return true;
}

void FakeRobot::DoCommandWristVelocity(double v) {
  if (silent_) return;
  commands_.push_back({Command::Kind::kVelocity, v, clock_.Now()});
  active_ = commands_.back();
}

void FakeRobot::DoCommandWristPosition(double p) {
  if (silent_) return;
  commands_.push_back({Command::Kind::kPosition, p, clock_.Now()});
  active_ = commands_.back();
}

FakeFrameSource::FakeFrameSource(ManualClock& clock, FakeFrameSourceOptions options)
    : clock_(clock), options_(std::move(options)) {
  const double f = 1.2 * options_.width;
  const sensors::CameraIntrinsics k{options_.width,
                                    options_.height,
                                    f,
                                    f,
                                    0.5 * (options_.width - 1),
                                    0.5 * (options_.height - 1)};
  rig_.rgb.name = "rgb";
  rig_.rgb.intrinsics = k;
  rig_.rgb.X_WC = sensors::LookAt({-0.3, 0.0, 0.4}, {0.0, 0.0, 0.05});
  rig_.depth = rig_.rgb;
  rig_.depth.name = "depth";
  rig_.has_thermal = options_.has_thermal;
  rig_.thermal = rig_.rgb;
  rig_.thermal.name = "thermal";
  rig_.frame_rate_hz = options_.frame_rate_hz;
  rig_.source = options_.source;
}

void FakeFrameSource::Pass(double dt_s) {
  clock_.Advance(dt_s);
  if (on_step_) on_step_(dt_s);
}

std::string FakeFrameSource::StallReport() const {
  return stalled_ ? "all cameras (" + options_.name + ") silent" : "";
}

std::optional<sensors::Frame> FakeFrameSource::DoNext(double timeout_s) {
  if (finished()) return std::nullopt;
  const double period = 1.0 / options_.frame_rate_hz;
  const double at = next_ > 0 ? clock_.Now() + period : clock_.Now();  // the next frame's time
  const bool silent = options_.silent_from_s && at >= *options_.silent_from_s;
  if (silent) {
    stalled_ = true;
    // The time waited passes, a period at a time, as it does for a lock-step simulator.
    const int steps = std::max(1, static_cast<int>(std::ceil(timeout_s / period - 1e-9)));
    for (int i = 0; i < steps; ++i)
      Pass(period);
    return std::nullopt;
  }
  if (next_ > 0) Pass(period);
  sensors::Frame f;
  f.index = next_++;
  f.time_s = clock_.Now();
  if (wrist_ != nullptr) {
    if (const auto w = wrist_->Wrist()) {
      f.wrist_angle_rad = w->position_rad;
      f.wrist_velocity_rad_s = w->velocity_rad_s;
    }
  }
  const cv::Size size(options_.width, options_.height);
  f.rgb = cv::Mat(size, CV_8UC3, cv::Scalar::all(f.index % 256));
  f.depth_mm = cv::Mat(size, CV_16UC1, cv::Scalar(options_.depth_mm));
  if (options_.has_thermal) {
    const double raw = std::round(rig_.thermal_scale.ToRaw(options_.scene_celsius));
    f.thermal = cv::Mat(size, CV_16UC1, cv::Scalar(raw));
  }
  return f;
}

FakeRig::FakeRig(FakeFrameSourceOptions frame_options, FakeRobotOptions robot_options)
    : robot(clock, std::move(robot_options)), frames(clock, std::move(frame_options)) {
  frames.SetOnStep([this](double dt) { robot.Step(dt, /*advance_clock=*/false); });
  frames.SetWrist(&robot);
}

}  // namespace decant::testing
