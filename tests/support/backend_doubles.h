// Test doubles for the engine's two backend interfaces, for tests that need a robot or a camera
// without the simulator's rendering: a clock the test sets, a wrist that integrates its commands
// the way Baxter's does, and a frame source that makes small frames in lock step. Both pass the
// conformance suites in backend_conformance.h (tests/core/robot/backend_doubles_test.cpp), so a
// test that uses them tests against the contract, not against a fake's quirks.
#pragma once

#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "decant/base/clock.h"
#include "decant/robot/robot_interface.h"
#include "decant/sensors/frame_source.h"

namespace decant::testing {

// Time that moves only when the test (or a lock-step double) moves it.
class ManualClock final : public Clock {
 public:
  double Now() const override { return now_s_; }
  void Set(double t_s) { now_s_ = t_s; }
  void Advance(double dt_s) { now_s_ += dt_s; }

 private:
  double now_s_ = 0.0;
};

struct FakeRobotOptions {
  std::string name = "fake robot";
  double command_timeout_s = 0.2;  // Baxter's
  double min_rad = -3.059;         // right_w2's limits (Baxter's URDF)
  double max_rad = 3.059;
  double max_speed_rad_s = 4.0;
  double position_gain_per_s = 5.0;  // a position command servos at gain * error, speed-limited
  double start_rad = 0.0;
  bool enables = true;  // false: Enable fails, as with no robot behind the topics
};

// A wrist joint that follows the latest command while it is younger than the command timeout,
// within its speed and position limits, on `clock`'s time; Step(dt) lets dt pass (the clock is
// advanced by whoever owns it, or by Step when `advance_clock`). It records what reached it,
// after the interface's own checks.
class FakeRobot final : public robot::RobotInterface {
 public:
  struct Command {
    enum class Kind { kVelocity, kPosition } kind;
    double value;
    double at_s;
  };

  FakeRobot(ManualClock& clock, FakeRobotOptions options = {});

  // Integrates the joint over dt (and advances the clock by dt when `advance_clock`).
  void Step(double dt_s, bool advance_clock = true);
  // The robot disables itself (an e-stop, a fault) until enabled again.
  void Disable(bool error, const std::string& message = "");
  // The robot stops answering (no new joint states, commands ignored) while `silent`.
  void SetSilent(bool silent) { silent_ = silent; }

  const std::vector<Command>& commands() const { return commands_; }
  int safe_stops() const { return safe_stops_; }
  int enable_calls() const { return enable_calls_; }

  std::optional<robot::JointState> Wrist() const override;
  robot::RobotState State() const override;
  void SafeStop() override;
  double command_timeout_s() const override { return options_.command_timeout_s; }
  std::string name() const override { return options_.name; }

 protected:
  bool DoEnable(double timeout_s) override;
  void DoCommandWristVelocity(double velocity_rad_s) override;
  void DoCommandWristPosition(double position_rad) override;

 private:
  ManualClock& clock_;
  FakeRobotOptions options_;
  double position_rad_;
  double velocity_rad_s_ = 0.0;
  std::optional<Command> active_;
  mutable std::optional<robot::JointState> last_state_;  // what a subscriber last heard
  bool enabled_ = false;
  bool silent_ = false;
  std::optional<robot::RobotState> fault_;
  std::vector<Command> commands_;
  int safe_stops_ = 0;
  int enable_calls_ = 0;
};

struct FakeFrameSourceOptions {
  std::string name = "fake camera";
  int width = 32, height = 24;  // every camera's size
  bool has_thermal = true;
  double frame_rate_hz = 30.0;
  std::string source = "robot";
  int frames = -1;                      // how many before the end; -1: endless
  std::optional<double> silent_from_s;  // no frames from this time on (the time still passes)
  double scene_celsius = 22.0;          // what the thermal image reads, everywhere
  unsigned short depth_mm = 600;        // what the depth image reads, everywhere
};

// Frames in lock step on `clock`: the first Next gives frame 0 at the clock's time; each later
// one advances the clock (and calls `on_step`, with the period) one frame period first. A frame
// due at or after `silent_from_s` does not come. Frame i's
// RGB is i % 256 in every channel, so tests can tell frames apart. A silent source advances the
// clock by the timeout it waited and returns nothing; an ended one returns nothing at once.
class FakeFrameSource final : public sensors::FrameSource {
 public:
  FakeFrameSource(ManualClock& clock, FakeFrameSourceOptions options = {});

  // Called with dt each time the source lets time pass (a lock-step robot's Step).
  void SetOnStep(std::function<void(double)> on_step) { on_step_ = std::move(on_step); }
  // Where frames get their wrist reading.
  void SetWrist(const robot::RobotInterface* robot) { wrist_ = robot; }
  int frames_sent() const { return next_; }

  const sensors::RigDescription& rig() const override { return rig_; }
  const Clock& clock() const override { return clock_; }
  bool finished() const override { return options_.frames >= 0 && next_ >= options_.frames; }
  std::string name() const override { return options_.name; }
  std::string StallReport() const override;

 protected:
  std::optional<sensors::Frame> DoNext(double timeout_s) override;

 private:
  void Pass(double dt_s);

  ManualClock& clock_;
  FakeFrameSourceOptions options_;
  sensors::RigDescription rig_;
  std::function<void(double)> on_step_;
  const robot::RobotInterface* wrist_ = nullptr;
  int next_ = 0;
  bool stalled_ = false;
};

// A robot and a camera on one clock in lock step, as the simulator backend is: each frame
// pulled moves the wrist one frame period.
struct FakeRig {
  explicit FakeRig(FakeFrameSourceOptions frames = {}, FakeRobotOptions robot = {});
  ManualClock clock;
  FakeRobot robot;
  FakeFrameSource frames;
};

}  // namespace decant::testing
