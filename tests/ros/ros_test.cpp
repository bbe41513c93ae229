// The ROS path for real: a roscore on a free local port, decant-sim-node serving the simulator on
// Baxter's and the cameras' topics, and `decant-cli pour --backend ros` pouring through them.
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>

#include "decant/dataset/sequence.h"
#include "decant/ros/ros_backend.h"
#include "support/cli_runner.h"
#include "support/ros_master.h"
#include "support/test_support.h"

namespace decant::ros_backend {
namespace {

TEST(BaxterMessages, CarryTheMd5TheRobotExpects) {
  EXPECT_EQ(JointCommandMd5(), "19bfec8434dd568ab3c633d187c36f2e");
  EXPECT_EQ(AssemblyStateMd5(), "356d9dd237ce73b2667da9235f541933");
}

TEST(RosBackend, PoursThroughBaxtersTopicsAgainstTheSimulatedNode) {
  testing::TempDir tmp;
  const testing::LocalRosMaster master(tmp.path());
  ASSERT_TRUE(master.up()) << "roscore did not come up on " << master.uri();
  testing::Child node(
      std::string(DECANT_SIM_NODE_PATH) +
      " --container small_bowl --initial-ml 350 --seed 11 --real-time-factor 0.5 > " +
      (tmp / "node.log").string() + " 2>&1");
  const auto r = testing::RunCli(
      "pour --backend ros --container small_bowl --target-ml 150 "
      "--initial-ml 350 --out " +
      (tmp / "pour").string() + " --ros-timeout-s 150 --json");
  ASSERT_EQ(r.status, 0) << r.out;
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["stop_reason"], "target reached");
  ASSERT_TRUE(j["actual_ml"].is_number()) << "no scale reading came over /decant/scale_ml";
  EXPECT_LT(std::abs(j["actual_ml"].get<double>() - 150.0), 25.0) << r.out;
  EXPECT_GT(j["max_tilt_deg"].get<double>(), 74.0);
  // The pour was recorded from the ROS topics.
  const auto report = dataset::CheckSequence(tmp / "pour");
  EXPECT_TRUE(report.ok()) << (report.problems.empty() ? "" : report.problems.front());
  const dataset::SequenceReader reader(tmp / "pour");
  EXPECT_GT(reader.frame_count(), 100);
  EXPECT_EQ(reader.meta().source, "sim");  // the rig parameter says it is the simulator
}

TEST(RosBag, ASequenceSurvivesARoundTripThroughABag) {
  testing::TempDir tmp;
  ASSERT_EQ(testing::RunCli("sim record --container small_bowl --initial-ml 350 --target-ml 150 "
                            "--seconds 1 --seed 3 --out " +
                            (tmp / "seq").string())
                .status,
            0);
  ASSERT_EQ(testing::RunCli("export-bag " + (tmp / "seq").string() + " --out " +
                            (tmp / "seq.bag").string())
                .status,
            0);
  const auto r = testing::RunCli("import-bag " + (tmp / "seq.bag").string() + " --out " +
                                 (tmp / "back").string() + " --json");
  ASSERT_EQ(r.status, 0) << r.out;
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["frames"], 30);
  EXPECT_EQ(j["unmatched"], 0);
  const dataset::SequenceReader a(tmp / "seq"), b(tmp / "back");
  ASSERT_EQ(b.frame_count(), a.frame_count());
  EXPECT_TRUE(dataset::CheckSequence(tmp / "back").ok());
  EXPECT_FALSE(b.has_truth());  // a bag carries no simulator truth
  for (int i : {0, 17, 29}) {
    const auto fa = a.ReadFrame(i), fb = b.ReadFrame(i);
    EXPECT_EQ(cv::norm(fa.rgb, fb.rgb, cv::NORM_INF), 0.0) << i;
    EXPECT_EQ(cv::norm(fa.depth_mm, fb.depth_mm, cv::NORM_INF), 0.0) << i;
    EXPECT_EQ(cv::norm(fa.thermal, fb.thermal, cv::NORM_INF), 0.0) << i;
    EXPECT_NEAR(fb.time_s, fa.time_s, 1e-6);
    EXPECT_NEAR(fb.wrist_angle_rad, fa.wrist_angle_rad, 1e-12);
    EXPECT_EQ(fb.scale_ml.has_value(), fa.scale_ml.has_value());
  }
  EXPECT_EQ(b.meta().rgb.intrinsics.fx, a.meta().rgb.intrinsics.fx);
}

TEST(RosBag, RefusesWhatIsNotABagOfTheRig) {
  testing::TempDir tmp;
  EXPECT_EQ(testing::RunCli("import-bag " + (tmp / "none.bag").string() + " --out " +
                            (tmp / "o").string())
                .status,
            3);
  testing::WriteText(tmp / "junk.bag", "this is not a bag");
  EXPECT_EQ(testing::RunCli("import-bag " + (tmp / "junk.bag").string() + " --out " +
                            (tmp / "o").string())
                .status,
            3);
}

}  // namespace
}  // namespace decant::ros_backend
