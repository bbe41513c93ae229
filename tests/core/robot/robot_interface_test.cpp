// RobotInterface's public methods check their arguments before a backend sees them (Drake's
// pattern: the public method validates, the protected virtual does the work): a command that is
// not finite never reaches the robot, and the refusal names the robot.
#include "decant/robot/robot_interface.h"

#include <cmath>
#include <limits>

#include <gtest/gtest.h>

#include "decant/base/error.h"
#include "support/backend_doubles.h"
#include "support/test_support.h"

namespace decant::robot {
namespace {

using testing::FakeRobot;
using testing::ManualClock;

constexpr double kNan = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();

testing::FakeRobotOptions Baxter() {
  testing::FakeRobotOptions o;
  o.name = "baxter";
  return o;
}

TEST(RobotInterface, ACommandThatIsNotFiniteNeverReachesTheRobot) {
  ManualClock clock;
  FakeRobot robot(clock, Baxter());
  for (double bad : {kNan, kInf, -kInf}) {
    EXPECT_THROW_WITH(robot.CommandWristVelocity(bad), InputError,
                      "robot 'baxter': wrist velocity command is not finite");
    EXPECT_THROW_WITH(robot.CommandWristPosition(bad), InputError,
                      "robot 'baxter': wrist position command is not finite");
  }
  EXPECT_TRUE(robot.commands().empty());
  // Finite ones do, whatever their size: limits are the robot's to keep.
  robot.CommandWristVelocity(1e6);
  robot.CommandWristPosition(-1e6);
  ASSERT_EQ(robot.commands().size(), 2u);
  EXPECT_EQ(robot.commands()[0].kind, FakeRobot::Command::Kind::kVelocity);
  EXPECT_EQ(robot.commands()[0].value, 1e6);
  EXPECT_EQ(robot.commands()[1].kind, FakeRobot::Command::Kind::kPosition);
}

TEST(RobotInterface, EnableRefusesATimeoutThatIsNegativeOrNotFinite) {
  ManualClock clock;
  FakeRobot robot(clock, Baxter());
  for (double bad : {-0.001, kNan, kInf})
    EXPECT_THROW_WITH(robot.Enable(bad), InputError,
                      "robot 'baxter': enable timeout must be finite and >= 0");
  EXPECT_EQ(robot.enable_calls(), 0);
  EXPECT_TRUE(robot.Enable(0.0));  // zero: try once, do not wait
  EXPECT_EQ(robot.enable_calls(), 1);
  EXPECT_TRUE(robot.State().enabled);
}

}  // namespace
}  // namespace decant::robot
