#include "decant/control/safety.h"

#include <cmath>

#include <gtest/gtest.h>

#include "decant/base/error.h"
#include "support/test_support.h"

namespace decant::control {
namespace {

SafetyInput Healthy() {
  SafetyInput in;
  in.now_s = 10.0;
  in.last_frame_s = 9.97;
  in.estimate_valid = true;
  in.estimate_ml = 120.0;
  in.spread_ml = 8.0;
  in.joint_state_s = 9.99;
  return in;
}

TEST(Safety, LetsAHealthyPourGoOn) {
  const SafetySupervisor s({});
  const auto v = s.Check(Healthy());
  EXPECT_FALSE(v.stop);
  EXPECT_EQ(v.reason, "");
}

TEST(Safety, StopsWhenFramesStop) {
  const SafetySupervisor s({});
  auto in = Healthy();
  in.last_frame_s = 9.2;
  const auto v = s.Check(in);
  EXPECT_TRUE(v.stop);
  EXPECT_FALSE(v.robot_unreachable);
  EXPECT_THAT(v.reason, ::testing::HasSubstr("frames stopped"));
  in.last_frame_s.reset();
  EXPECT_TRUE(s.Check(in).stop);
}

TEST(Safety, StopsWhenTheEstimateIsLostOrTooUncertain) {
  const SafetySupervisor s({});
  auto in = Healthy();
  in.estimate_ml = std::nan("");
  EXPECT_EQ(s.Check(in).reason, "estimate lost");
  in = Healthy();
  in.estimate_valid = false;
  EXPECT_EQ(s.Check(in).reason, "estimate lost");
  in = Healthy();
  in.spread_ml = 75.0;
  EXPECT_THAT(s.Check(in).reason, ::testing::HasSubstr("too uncertain"));
}

TEST(Safety, ARobotThatStopsAnsweringCannotBeTurned) {
  const SafetySupervisor s({});
  auto in = Healthy();
  in.joint_state_s = 9.0;
  auto v = s.Check(in);
  EXPECT_TRUE(v.stop);
  EXPECT_TRUE(v.robot_unreachable);
  EXPECT_THAT(v.reason, ::testing::HasSubstr("stopped answering"));
  in = Healthy();
  in.robot_fault = "e-stop asserted";
  v = s.Check(in);
  EXPECT_TRUE(v.robot_unreachable);
  EXPECT_THAT(v.reason, ::testing::HasSubstr("e-stop"));
  in = Healthy();
  in.robot_enabled = false;
  EXPECT_EQ(s.Check(in).reason, "robot disabled");
}

TEST(Safety, AClockThatJumpsBackStopsThePourButLeavesTheRobotToTurnIt) {
  const SafetySupervisor s({});
  auto in = Healthy();
  in.clock_back_s = 0.005;  // jitter
  EXPECT_FALSE(s.Check(in).stop);
  in.clock_back_s = 5.0;
  const auto v = s.Check(in);
  EXPECT_TRUE(v.stop);
  EXPECT_FALSE(v.robot_unreachable);
  EXPECT_THAT(v.reason, ::testing::HasSubstr("clock jumped back 5.00 s"));
}

TEST(Safety, LimitsVelocityAndStaysInsideTheJointRange) {
  SafetyOptions o;
  const SafetySupervisor s(o);
  EXPECT_DOUBLE_EQ(s.Limit(0.0, 10.0, 0.033), o.joint_velocity_limit_rad_s);
  EXPECT_DOUBLE_EQ(s.Limit(0.0, -10.0, 0.033), -o.joint_velocity_limit_rad_s);
  EXPECT_DOUBLE_EQ(s.Limit(0.0, std::nan(""), 0.033), 0.0);
  // Near the upper limit it slows so that one period ends at the limit less the margin.
  const double near = o.joint_upper_rad - o.joint_margin_rad - 0.01;
  const double v = s.Limit(near, 2.0, 0.1);
  EXPECT_NEAR(near + v * 0.1, o.joint_upper_rad - o.joint_margin_rad, 1e-12);
  // Past it, only motion back into the range is allowed.
  EXPECT_DOUBLE_EQ(s.Limit(o.joint_upper_rad, 1.0, 0.1), 0.0);
  EXPECT_DOUBLE_EQ(s.Limit(o.joint_upper_rad, -1.0, 0.1), -1.0);
  EXPECT_DOUBLE_EQ(s.Limit(o.joint_lower_rad, -1.0, 0.1), 0.0);
}

TEST(Safety, RefusesBadOptions) {
  SafetyOptions o;
  o.frame_timeout_s = 0.0;
  EXPECT_THROW_WITH(SafetySupervisor{o}, InputError, "frame_timeout_s");
  o = {};
  o.joint_lower_rad = 4.0;
  EXPECT_THROW_WITH(SafetySupervisor{o}, InputError, "joint_lower_rad");
}

}  // namespace
}  // namespace decant::control
