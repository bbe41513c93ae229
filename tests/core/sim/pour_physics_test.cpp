#include "decant/sim/pour_physics.h"

#include <cmath>

#include <gtest/gtest.h>

#include "decant/base/error.h"
#include "decant/sim/config.h"
#include "decant/sim/rig.h"
#include "support/test_support.h"

namespace decant::sim {
namespace {

constexpr double kDeg = M_PI / 180.0;

struct PourRig {
  SimConfig config;
  SceneSample sample;
  std::unique_ptr<Rig> rig;
  std::unique_ptr<PourPhysics> physics;

  PourRig(const std::string& target, double initial_ml, double slosh_hz = 3.0) {
    sample.X_WR = Eigen::Isometry3d::Identity();
    sample.pivot_W = Eigen::Vector3d(config.rig.wrist_pivot_W[0], config.rig.wrist_pivot_W[1],
                                     config.rig.wrist_pivot_W[2]);
    rig = std::make_unique<Rig>(config, sample);
    PourParameters p;
    p.slosh_frequency_hz = slosh_hz;
    physics = std::make_unique<PourPhysics>(testing::BuiltinContainer("source_cup").cavity(),
                                            testing::BuiltinContainer(target).cavity(), sample.X_WR,
                                            initial_ml, p);
  }
  void Step(double dt, double tilt) { physics->Step(dt, rig->X_WS(tilt), tilt); }
  double Sum() const {
    const auto& s = physics->state();
    return s.source_ml + s.in_flight_ml + s.target_ml + s.spilled_ml;
  }
};

TEST(WeirFlow, GrowsWithTheHeadToTheThreeHalvesPower) {
  const double q1 = WeirFlow(0.6, 0.03, 0.002);
  const double q2 = WeirFlow(0.6, 0.03, 0.008);
  EXPECT_NEAR(q2 / q1, std::pow(4.0, 1.5), 1e-9);
  EXPECT_NEAR(WeirFlow(0.6, 0.03, 0.004) / WeirFlow(0.3, 0.03, 0.004), 2.0, 1e-12);
  EXPECT_EQ(WeirFlow(0.6, 0.03, 0.0), 0.0);
  EXPECT_EQ(WeirFlow(0.6, 0.03, -0.01), 0.0);
  // Cd (2/3) sqrt(2 g) b h^1.5 with numbers: 0.6 * 0.6667 * 4.4294 * 0.03 * 0.004^1.5.
  EXPECT_NEAR(WeirFlow(0.6, 0.03, 0.004),
              0.6 * (2.0 / 3.0) * std::sqrt(2 * 9.81) * 0.03 * std::pow(0.004, 1.5), 1e-15);
}

TEST(PourPhysics, ConservesVolumeEveryStepAndTargetNeverDecreases) {
  PourRig s("tan_mug", 380.0);
  double last_target = 0.0;
  const double dt = 1.0 / 120.0;
  for (int i = 0; i < 25 * 120; ++i) {
    const double t = i * dt;
    // Fast pre-tilt, a wobbling pour, a fast return: slosh and overshoot included.
    double tilt = t < 2.0 ? 40.0 * kDeg * t : 80.0 * kDeg + 6.0 * kDeg * std::sin(2.0 * t);
    if (t > 20.0) tilt = std::max(0.0, 86.0 * kDeg - 90.0 * kDeg * (t - 20.0));
    s.Step(dt, tilt);
    ASSERT_NEAR(s.Sum(), 380.0, 0.1) << "t = " << t;
    const auto& st = s.physics->state();
    ASSERT_GE(st.target_ml, last_target) << "t = " << t;
    ASSERT_GE(st.source_ml, 0.0);
    ASSERT_GE(st.in_flight_ml, -1e-9);
    last_target = st.target_ml;
  }
  EXPECT_GT(last_target, 50.0);  // it did pour
}

TEST(PourPhysics, NoOutflowBelowTheTiltWhereLiquidReachesTheLip) {
  for (double initial : {300.0, 400.0}) {
    SCOPED_TRACE(initial);
    PourRig s("tan_mug", initial);
    const double lip = testing::BuiltinContainer("source_cup").cavity().LipTiltRad(initial);
    // Quasi-static: 1 degree per second, so the slosh stays at rest.
    const double dt = 1.0 / 120.0;
    double first_flow_tilt = -1.0;
    for (int i = 0; i < 100 * 120 && first_flow_tilt < 0.0; ++i) {
      const double tilt = i * dt * kDeg;
      s.Step(dt, tilt);
      if (s.physics->state().flow_ml_s > 0.0) first_flow_tilt = tilt;
      if (tilt < lip - 0.2 * kDeg) {
        ASSERT_EQ(s.physics->state().flow_ml_s, 0.0) << tilt / kDeg;
      }
    }
    ASSERT_GT(first_flow_tilt, 0.0);
    EXPECT_NEAR(first_flow_tilt, lip, 0.5 * kDeg);
  }
}

TEST(PourPhysics, FastMovesOvershoot) {
  // The same final tilt reached fast pours more at first than reached slowly: the surface
  // swings past its level.
  auto poured_after = [](double ramp_s) {
    PourRig s("small_bowl", 350.0, 2.0);
    const double dt = 1.0 / 240.0;
    const double goal = 78.0 * kDeg;
    double peak_flow = 0.0;
    for (int i = 0; i < static_cast<int>((ramp_s + 1.0) / dt); ++i) {
      const double t = i * dt;
      s.Step(dt, std::min(goal, goal * t / ramp_s));
      peak_flow = std::max(peak_flow, s.physics->state().flow_ml_s);
    }
    return peak_flow;
  };
  EXPECT_GT(poured_after(0.5), 1.3 * poured_after(6.0));
}

TEST(PourPhysics, AStreamThatMissesTheOpeningSpills) {
  PourRig s("tan_mug", 380.0);
  // Move the target 20 cm away from under the lip.
  Eigen::Isometry3d far = Eigen::Isometry3d::Identity();
  far.translation() = Eigen::Vector3d(0.2, 0.0, 0.0);
  PourPhysics physics(testing::BuiltinContainer("source_cup").cavity(),
                      testing::BuiltinContainer("tan_mug").cavity(), far, 380.0, PourParameters{});
  const double dt = 1.0 / 120.0;
  for (int i = 0; i < 10 * 120; ++i) {
    const double tilt = std::min(85.0 * kDeg, i * dt * 30.0 * kDeg);
    physics.Step(dt, s.rig->X_WS(tilt), tilt);
  }
  EXPECT_EQ(physics.state().target_ml, 0.0);
  EXPECT_GT(physics.state().spilled_ml, 50.0);
}

TEST(PourPhysics, OverflowSpills) {
  PourRig s("tan_mug", 1000.0);
  const double dt = 1.0 / 120.0;
  // A slow tilt keeps the head small, so the stream lands in the mug until it brims over.
  for (int i = 0; i < 45 * 120; ++i)
    s.Step(dt, std::min(88.0 * kDeg, i * dt * 2.0 * kDeg));
  const auto& st = s.physics->state();
  EXPECT_NEAR(st.target_ml, testing::BuiltinContainer("tan_mug").cavity().capacity_ml(), 1e-6);
  EXPECT_GT(st.spilled_ml, 100.0);
  EXPECT_NEAR(s.Sum(), 1000.0, 0.1);
}

TEST(PourPhysics, RefusesMoreThanTheSourceHolds) {
  EXPECT_THROW_WITH(PourRig("tan_mug", 5000.0), InputError, "initial volume");
}

}  // namespace
}  // namespace decant::sim
