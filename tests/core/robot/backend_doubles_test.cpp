// The test doubles keep the contracts of the interfaces they stand in for (backend_conformance.h),
// and do what their knobs say: a command timeout, faults, silence, lock step.
#include "support/backend_doubles.h"

#include <gtest/gtest.h>

#include "support/backend_conformance.h"

namespace decant::testing {
namespace {

TEST(FakeRobot, KeepsTheRobotInterfaceContract) {
  ManualClock clock;
  FakeRobot robot(clock);
  RobotConformance check;
  check.advance = [&] { robot.Step(1.0 / 30.0); };
  check.clock = &clock;
  check.limits = JointLimits{};
  ExpectRobotInterfaceConforms(robot, check);
}

TEST(FakeRobot, AnAbsentRobotStillKeepsTheContract) {
  ManualClock clock;
  FakeRobotOptions absent;
  absent.enables = false;
  FakeRobot robot(clock, absent);
  RobotConformance check;
  check.clock = &clock;
  check.enables = false;
  ExpectRobotInterfaceConforms(robot, check);
  EXPECT_FALSE(robot.State().enabled);
}

TEST(FakeRig, KeepsBothContractsInLockStep) {
  FakeRig rig;
  FrameSourceConformance frames;
  frames.frames = 10;
  ExpectFrameSourceConforms(rig.frames, frames);
  RobotConformance check;
  check.advance = [&] { (void)rig.frames.Next(1.0); };
  check.clock = &rig.frames.clock();
  check.limits = JointLimits{};
  ExpectRobotInterfaceConforms(rig.robot, check);
  // The frames carried the wrist the robot reported.
  rig.robot.CommandWristVelocity(-0.5);
  const auto f = rig.frames.Next(1.0);
  ASSERT_TRUE(f.has_value());
  EXPECT_EQ(f->wrist_angle_rad, rig.robot.Wrist()->position_rad);
  EXPECT_EQ(f->wrist_velocity_rad_s, -0.5);
}

TEST(FakeRobot, HoldsStillOnceTheLatestCommandIsOlderThanItsTimeout) {
  ManualClock clock;
  FakeRobotOptions o;
  o.command_timeout_s = 0.2;
  FakeRobot robot(clock, o);
  ASSERT_TRUE(robot.Enable(0.0));
  robot.CommandWristVelocity(1.0);
  robot.Step(0.1);
  EXPECT_NEAR(robot.Wrist()->position_rad, 0.1, 1e-12);
  robot.Step(0.1);  // 0.2 s old: still in time
  EXPECT_NEAR(robot.Wrist()->position_rad, 0.2, 1e-12);
  robot.Step(0.1);  // 0.3 s old: dropped
  EXPECT_NEAR(robot.Wrist()->position_rad, 0.2, 1e-12);
  EXPECT_EQ(robot.Wrist()->velocity_rad_s, 0.0);
  EXPECT_DOUBLE_EQ(robot.Wrist()->stamp_s, 0.3);
}

TEST(FakeRobot, FaultsAndSilenceAreWhatTheEngineMeets) {
  ManualClock clock;
  FakeRobot robot(clock);
  ASSERT_TRUE(robot.Enable(0.0));
  robot.Disable(/*error=*/true, "joint fault");
  robot::RobotState s = robot.State();
  EXPECT_FALSE(s.enabled);
  EXPECT_TRUE(s.error);
  EXPECT_EQ(s.message, "joint fault");
  robot.CommandWristVelocity(1.0);
  robot.Step(0.1);
  EXPECT_EQ(robot.Wrist()->position_rad, 0.0) << "a disabled robot moved";
  ASSERT_TRUE(robot.Enable(0.0));  // an operator's enable clears it
  EXPECT_TRUE(robot.State().enabled);
  // Silent: the last joint state, stamped when it was heard; commands ignored.
  const double heard = robot.Wrist()->stamp_s;
  robot.SetSilent(true);
  clock.Advance(0.5);
  EXPECT_EQ(robot.Wrist()->stamp_s, heard);
  const std::size_t sent = robot.commands().size();
  robot.CommandWristVelocity(0.3);
  EXPECT_EQ(robot.commands().size(), sent);
  robot.SetSilent(false);
  EXPECT_DOUBLE_EQ(robot.Wrist()->stamp_s, clock.Now());
  robot.SafeStop();
  EXPECT_EQ(robot.safe_stops(), 1);
}

}  // namespace
}  // namespace decant::testing
