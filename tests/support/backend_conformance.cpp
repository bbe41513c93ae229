#include "support/backend_conformance.h"

#include <chrono>
#include <cmath>
#include <limits>
#include <string>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "decant/base/error.h"
#include "support/test_support.h"

namespace decant::testing {
namespace {

constexpr double kNan = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();

double WallSeconds(const std::function<void()>& f) {
  const auto t0 = std::chrono::steady_clock::now();
  f();
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

// The wrist's state, or a failure when the robot has none.
std::optional<robot::JointState> WristNow(const robot::RobotInterface& robot) {
  const auto w = robot.Wrist();
  EXPECT_TRUE(w.has_value()) << "no wrist state from a robot that is moving";
  return w;
}

class RobotChecker {
 public:
  RobotChecker(robot::RobotInterface& robot, const RobotConformance& options)
      : robot_(robot), options_(options) {}

  void Run() {
    Identity();
    RefusesWhatIsNotFinite();
    EXPECT_NO_THROW(robot_.SafeStop()) << "SafeStop before Enable";
    CheckState();
    Enables();
    if (!options_.advance) return;
    if (::testing::Test::HasFatalFailure()) return;
    Moves();
    HoldsAfterTheCommandTimeout();
    SafeStopHoldsAtOnce();
    ReachesAPosition();
    if (options_.limits) KeepsItsLimits(*options_.limits);
  }

 private:
  // The state, checked: finite, on the clock, never going back.
  std::optional<robot::JointState> CheckState() {
    const auto w = robot_.Wrist();
    if (!w) return w;
    EXPECT_TRUE(std::isfinite(w->position_rad)) << w->position_rad;
    EXPECT_TRUE(std::isfinite(w->velocity_rad_s)) << w->velocity_rad_s;
    EXPECT_TRUE(std::isfinite(w->stamp_s)) << w->stamp_s;
    if (options_.clock != nullptr) {
      EXPECT_LE(w->stamp_s, options_.clock->Now() + 1e-9) << "a joint state from the future";
    }
    if (last_stamp_) {
      EXPECT_GE(w->stamp_s, *last_stamp_) << "joint state stamps went back";
    }
    last_stamp_ = w->stamp_s;
    if (options_.limits) {
      const JointLimits& l = *options_.limits;
      EXPECT_GE(w->position_rad, l.min_rad - 1e-6);
      EXPECT_LE(w->position_rad, l.max_rad + 1e-6);
      EXPECT_LE(std::abs(w->velocity_rad_s), l.max_speed_rad_s + 1e-6);
    }
    return w;
  }

  // `periods` periods pass, with `each` (a command, say) before every one; every state checked.
  void Pass(int periods, const std::function<void()>& each = {}) {
    for (int i = 0; i < periods; ++i) {
      if (each) each();
      options_.advance();
      CheckState();
    }
  }
  int Periods(double seconds) const {
    return static_cast<int>(std::ceil(seconds / options_.period_s - 1e-9));
  }

  void Identity() {
    EXPECT_FALSE(robot_.name().empty());
    const double t = robot_.command_timeout_s();
    EXPECT_TRUE(std::isfinite(t) && t > 0.0 && t <= 10.0) << "command_timeout_s() = " << t;
  }

  void RefusesWhatIsNotFinite() {
    const std::string name = robot_.name();
    for (double bad : {kNan, kInf, -kInf}) {
      EXPECT_THROW_WITH(robot_.CommandWristVelocity(bad), InputError, name.c_str(), "not finite");
      EXPECT_THROW_WITH(robot_.CommandWristPosition(bad), InputError, name.c_str(), "not finite");
      EXPECT_THROW_WITH(robot_.Enable(bad), InputError, name.c_str(), "timeout");
    }
    EXPECT_THROW_WITH(robot_.Enable(-0.5), InputError, name.c_str(), "timeout");
  }

  void Enables() {
    const double timeout = 0.3;
    bool enabled = false;
    const double took = WallSeconds([&] { enabled = robot_.Enable(timeout); });
    EXPECT_LE(took, timeout + options_.slack_s) << "Enable(" << timeout << ") took " << took;
    EXPECT_EQ(enabled, options_.enables);
    const robot::RobotState s = robot_.State();
    if (enabled) {
      EXPECT_TRUE(s.enabled && !s.stopped && !s.error)
          << "enabled, yet State() says enabled " << s.enabled << ", stopped " << s.stopped
          << ", error " << s.error << ": " << s.message;
      EXPECT_TRUE(robot_.Enable(timeout)) << "enabling an enabled robot";
    } else {
      EXPECT_FALSE(s.enabled) << "Enable said false, State() says enabled";
    }
    // Finite commands are never refused, whether or not the robot can act on them.
    const auto w = robot_.Wrist();
    EXPECT_NO_THROW(robot_.CommandWristVelocity(0.0));
    EXPECT_NO_THROW(robot_.CommandWristPosition(w ? w->position_rad : 0.0));
    EXPECT_NO_THROW(robot_.SafeStop());
    EXPECT_NO_THROW(robot_.SafeStop()) << "SafeStop twice";
  }

  void Moves() {
    SCOPED_TRACE("a velocity command re-sent every period");
    Pass(Periods(0.3));  // settle after the SafeStop above
    const auto before = WristNow(robot_);
    Pass(Periods(0.5), [&] { robot_.CommandWristVelocity(0.4); });
    const auto after = WristNow(robot_);
    if (!before || !after) return;
    EXPECT_GT(after->position_rad - before->position_rad, 0.05)
        << "0.4 rad/s for 0.5 s moved the wrist from " << before->position_rad << " to "
        << after->position_rad;
    EXPECT_GT(after->velocity_rad_s, 0.1);
  }

  // Whether the wrist stays within `tolerance_rad` over the next `seconds`.
  void ExpectStill(double seconds, const char* why) {
    const auto a = WristNow(robot_);
    Pass(Periods(seconds));
    const auto b = WristNow(robot_);
    if (!a || !b) return;
    EXPECT_NEAR(b->position_rad, a->position_rad, 2e-3) << why;
    EXPECT_NEAR(b->velocity_rad_s, 0.0, 0.02) << why;
  }

  void HoldsAfterTheCommandTimeout() {
    SCOPED_TRACE("commands stop coming");
    Pass(Periods(robot_.command_timeout_s() + 0.3));
    ExpectStill(0.3, "the wrist moved on after the command timeout");
  }

  void SafeStopHoldsAtOnce() {
    SCOPED_TRACE("SafeStop with a command younger than the timeout");
    Pass(Periods(0.3), [&] { robot_.CommandWristVelocity(-0.4); });
    robot_.SafeStop();
    Pass(Periods(0.15));  // the joint's own deceleration
    ExpectStill(0.3, "the wrist moved on after SafeStop");
  }

  void ReachesAPosition() {
    SCOPED_TRACE("a position command re-sent every period");
    const auto start = WristNow(robot_);
    if (!start) return;
    const double goal = start->position_rad + 0.25;
    Pass(Periods(1.5), [&] { robot_.CommandWristPosition(goal); });
    const auto end = WristNow(robot_);
    if (end) {
      EXPECT_NEAR(end->position_rad, goal, 0.03);
    }
    robot_.SafeStop();
    Pass(Periods(0.3));
  }

  void KeepsItsLimits(const JointLimits& limits) {
    SCOPED_TRACE("asked to go past its limits");
    // Three times its speed, towards the upper limit, for long enough to get there.
    const auto start = WristNow(robot_);
    if (!start) return;
    const double to_go = limits.max_rad - start->position_rad;
    Pass(Periods(to_go / limits.max_speed_rad_s + 0.5),
         [&] { robot_.CommandWristVelocity(3.0 * limits.max_speed_rad_s); });
    const auto end = WristNow(robot_);
    if (end) {
      EXPECT_NEAR(end->position_rad, limits.max_rad, 0.02) << "did not reach its limit";
    }
    robot_.SafeStop();
    Pass(Periods(0.2));
  }

  robot::RobotInterface& robot_;
  const RobotConformance& options_;
  std::optional<double> last_stamp_;
};

void ExpectCameraValid(const sensors::Camera& camera, const char* which) {
  SCOPED_TRACE(which);
  EXPECT_NO_THROW(camera.intrinsics.Validate(which));
  EXPECT_EQ(sensors::RigidTransformProblem(camera.X_WC, 100.0), "");
}

void ExpectRigValid(const sensors::RigDescription& rig) {
  ExpectCameraValid(rig.rgb, "rgb camera");
  ExpectCameraValid(rig.depth, "depth camera");
  if (rig.has_thermal) {
    ExpectCameraValid(rig.thermal, "thermal camera");
    EXPECT_TRUE(rig.thermal_scale.kelvin_per_count > 0.0 &&
                std::isfinite(rig.thermal_scale.kelvin_per_count))
        << rig.thermal_scale.kelvin_per_count;
    EXPECT_TRUE(std::isfinite(rig.thermal_scale.offset_kelvin));
  }
  EXPECT_TRUE(rig.frame_rate_hz > 0.0 && rig.frame_rate_hz <= 1000.0) << rig.frame_rate_hz;
  EXPECT_TRUE(rig.depth_unit_m > 0.0 && rig.depth_unit_m <= 0.1) << rig.depth_unit_m;
  EXPECT_THAT(rig.source, ::testing::AnyOf("sim", "robot"));
  EXPECT_TRUE(rig.truth.is_object());
  if (rig.source != "sim") {
    EXPECT_TRUE(rig.truth.empty()) << "truth from a real rig";
  }
}

// Whether `m` holds pixels of its own that nothing else refers to (empty counts): a frame is
// handed over by value, and the source keeps no share of its images.
bool OwnsItsPixels(const cv::Mat& m) {
  return m.empty() || (m.u != nullptr && m.u->refcount == 1);
}

void ExpectFrameValid(const sensors::Frame& f, const sensors::RigDescription& rig) {
  SCOPED_TRACE("frame " + std::to_string(f.index));
  EXPECT_TRUE(OwnsItsPixels(f.rgb)) << "the source kept a share of the rgb image";
  EXPECT_TRUE(OwnsItsPixels(f.depth_mm)) << "the source kept a share of the depth image";
  EXPECT_TRUE(OwnsItsPixels(f.thermal)) << "the source kept a share of the thermal image";
  EXPECT_TRUE(OwnsItsPixels(f.truth_mask)) << "the source kept a share of the truth mask";
  const auto size = [](const sensors::Camera& c) {
    return cv::Size(c.intrinsics.width, c.intrinsics.height);
  };
  EXPECT_EQ(f.rgb.type(), CV_8UC3);
  EXPECT_EQ(f.rgb.size(), size(rig.rgb));
  EXPECT_EQ(f.depth_mm.type(), CV_16UC1);
  EXPECT_EQ(f.depth_mm.size(), size(rig.depth));
  if (rig.has_thermal) {
    EXPECT_EQ(f.thermal.type(), CV_16UC1);
    EXPECT_EQ(f.thermal.size(), size(rig.thermal));
  } else {
    EXPECT_TRUE(f.thermal.empty()) << "a thermal image from a rig without a thermal camera";
  }
  if (!f.truth_mask.empty()) {
    EXPECT_EQ(f.truth_mask.type(), CV_8UC1);
    EXPECT_EQ(f.truth_mask.size(), size(rig.rgb));
  }
  EXPECT_TRUE(std::isfinite(f.time_s));
  EXPECT_TRUE(std::isfinite(f.wrist_angle_rad));
  EXPECT_TRUE(std::isfinite(f.wrist_velocity_rad_s));
  if (f.scale_ml) {
    EXPECT_TRUE(std::isfinite(*f.scale_ml)) << *f.scale_ml;
  }
  if (rig.source != "sim") {
    EXPECT_FALSE(f.truth.has_value()) << "truth from a real rig";
    EXPECT_TRUE(f.truth_mask.empty()) << "a truth mask from a real rig";
  }
  if (f.truth) {
    const sensors::FrameTruth& t = *f.truth;
    for (double ml : {t.source_ml, t.in_flight_ml, t.target_ml, t.spilled_ml})
      EXPECT_TRUE(std::isfinite(ml) && ml >= -1e-6) << ml;
  }
}

}  // namespace

void ExpectRobotInterfaceConforms(robot::RobotInterface& robot, const RobotConformance& options) {
  SCOPED_TRACE("robot '" + robot.name() + "'");
  RobotChecker(robot, options).Run();
}

void ExpectFrameSourceConforms(sensors::FrameSource& source,
                               const FrameSourceConformance& options) {
  SCOPED_TRACE("frame source '" + source.name() + "'");
  const std::string name = source.name();
  EXPECT_FALSE(name.empty());
  for (double bad : {-0.1, kNan, kInf})
    EXPECT_THROW_WITH(source.Next(bad), InputError, name.c_str(), "timeout");
  const sensors::RigDescription& rig = source.rig();
  ExpectRigValid(rig);
  EXPECT_NO_THROW((void)source.StallReport());

  const Clock& clock = source.clock();
  double last_now = clock.Now();
  EXPECT_TRUE(std::isfinite(last_now));
  std::optional<sensors::Frame> last;
  int got = 0;
  const int pulls = std::max(1, options.frames);
  for (int i = 0; i < pulls; ++i) {
    const bool was_finished = source.finished();
    std::optional<sensors::Frame> f;
    const double took = WallSeconds([&] { f = source.Next(options.timeout_s); });
    EXPECT_LE(took, options.timeout_s + options.slack_s)
        << "Next(" << options.timeout_s << ") took " << took << " s";
    const double now = clock.Now();
    EXPECT_GE(now, last_now) << "the source's clock went back";
    last_now = now;
    if (was_finished) {
      EXPECT_FALSE(f.has_value()) << "a frame after finished() said the end";
    }
    if (!f) {
      if (options.sends && !options.finite)
        ADD_FAILURE() << "Next " << i << " gave no frame from a source that sends";
      if (options.finite) break;
      continue;
    }
    EXPECT_TRUE(options.sends) << "a frame from a source with nothing behind it";
    ++got;
    ExpectFrameValid(*f, rig);
    EXPECT_LE(f->time_s, now + 1e-9) << "a frame stamped ahead of the source's clock";
    if (last) {
      EXPECT_GT(f->index, last->index) << "frame indices must increase";
      EXPECT_GT(f->time_s, last->time_s) << "frame stamps must increase";
      if (options.steady_rate) {
        const double period = 1.0 / rig.frame_rate_hz;
        EXPECT_NEAR(f->time_s - last->time_s, period, 0.5 * period)
            << "frames " << last->index << " and " << f->index;
      }
    }
    last = std::move(f);
  }
  if (options.sends) {
    EXPECT_GT(got, 0) << "no frame at all";
  }
  if (options.finite) {
    // The end: within `frames`, and for good.
    if (!source.finished()) {
      EXPECT_FALSE(source.Next(options.timeout_s).has_value());
    }
    EXPECT_TRUE(source.finished()) << "a finite source not finished after " << got << " frames";
    for (int i = 0; i < 2; ++i) {
      std::optional<sensors::Frame> f;
      const double took = WallSeconds([&] { f = source.Next(0.0); });
      EXPECT_FALSE(f.has_value()) << "a frame after the end";
      EXPECT_LE(took, options.slack_s) << "Next(0) at the end took " << took << " s";
      EXPECT_TRUE(source.finished()) << "finished() went back to false";
    }
  } else if (options.sends) {
    EXPECT_FALSE(source.finished()) << "an endless source said it finished";
  }
}

}  // namespace decant::testing
