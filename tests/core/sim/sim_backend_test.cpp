// The simulator behind the engine's two interfaces keeps both contracts (backend_conformance.h):
// in lock step, each frame pulled moves the wrist one frame period, so the robot's checks let
// time pass by pulling frames. Cameras a tenth of the paper's size keep it fast.
#include "decant/sim/sim_backend.h"

#include <gtest/gtest.h>

#include "support/backend_conformance.h"
#include "support/test_support.h"

namespace decant::sim {
namespace {

SimConfig SmallCameras(bool thermal = true) {
  SimConfig c;
  c.rig.rgb = {64, 48, 57.03422, 57.03422, 31.5, 23.5};
  c.rig.thermal = {64, 52, 60.0, 60.0, 31.5, 25.5};
  c.rig.has_thermal = thermal;
  return c;
}

std::unique_ptr<World> SmallWorld(const SimConfig& config, std::uint64_t seed) {
  return std::make_unique<World>(config, testing::BuiltinContainer("tan_mug"),
                                 testing::BuiltinContainer("source_cup"), 300.0, seed);
}

TEST(SimBackend, KeepsTheFrameSourceAndRobotInterfaceContracts) {
  SimBackend backend(SmallWorld(SmallCameras(), 5));
  testing::FrameSourceConformance frames;
  frames.frames = 6;
  testing::ExpectFrameSourceConforms(backend.frames(), frames);
  testing::RobotConformance robot;
  robot.advance = [&] { (void)backend.frames().Next(1.0); };
  robot.period_s = backend.world().frame_period_s();
  robot.clock = &backend.frames().clock();
  robot.limits = testing::JointLimits{-backend.world().config().rig.wrist_limit_rad,
                                      backend.world().config().rig.wrist_limit_rad,
                                      backend.world().config().rig.wrist_velocity_limit_rad_s};
  testing::ExpectRobotInterfaceConforms(backend.robot(), robot);
}

TEST(SimBackend, AColourOnlyRigKeepsTheFrameSourceContract) {
  SimBackend backend(SmallWorld(SmallCameras(/*thermal=*/false), 6));
  EXPECT_FALSE(backend.frames().rig().has_thermal);
  testing::FrameSourceConformance frames;
  frames.frames = 3;
  testing::ExpectFrameSourceConforms(backend.frames(), frames);
}

}  // namespace
}  // namespace decant::sim
