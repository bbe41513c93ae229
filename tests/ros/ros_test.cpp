// The ROS path for real: a ROS master on a free local port, decant-sim-node serving the simulator
// on Baxter's and the cameras' topics, and `decant-cli pour --backend ros` pouring through them;
// and the faults a lab meets on that path: a camera topic that stalls, a robot that faults, a clock
// that jumps back, a master that dies mid-pour.
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>

#include <chrono>
#include <fstream>
#include <future>
#include <regex>
#include <string>
#include <thread>

#include "decant/dataset/sequence.h"
#include "decant/ros/ros_backend.h"
#include "support/backend_conformance.h"
#include "support/cli_runner.h"
#include "support/csv_table.h"
#include "support/fixtures.h"
#include "support/ros_master.h"
#include "support/test_support.h"

namespace decant::ros_backend {
namespace {

TEST(BaxterMessages, CarryTheMd5TheRobotExpects) {
  EXPECT_EQ(JointCommandMd5(), "19bfec8434dd568ab3c633d187c36f2e");
  EXPECT_EQ(AssemblyStateMd5(), "356d9dd237ce73b2667da9235f541933");
}

// Baxter and the camera topics in this process, against a master with nothing behind the topics:
// both keep their interfaces' contracts (backend_conformance.h) with no robot and no camera, as a
// rig switched off does: Enable fails within its timeout, Next is silence within its timeout.
TEST(RosConformance, BaxterAndTheCameraTopicsKeepTheContractsWithNothingBehindThem) {
  testing::TempDir tmp;
  testing::LocalRosMaster master(tmp.path());
  ASSERT_TRUE(master.up()) << "the ROS master did not come up on " << master.uri();
  InitRos("decant_conformance_test", 10.0);
  const RosClock clock;
  {
    const auto robot = MakeBaxterRobot(clock);
    testing::RobotConformance r;
    r.clock = &clock;
    r.enables = false;  // no robot answers /robot/state
    testing::ExpectRobotInterfaceConforms(*robot, r);
    EXPECT_FALSE(robot->Wrist().has_value()) << "a joint state with no robot";
  }
  testing::TinySequence rig;
  rig.source = "robot";
  rig.frames = 0;
  const std::filesystem::path dir = testing::WriteTinySequence(tmp / "rig", rig);
  {
    const auto frames = MakeRosFrameSource(clock, (dir / "meta.json").string());
    testing::FrameSourceConformance f;
    f.frames = 2;
    f.timeout_s = 0.2;
    f.sends = false;  // no camera publishes
    testing::ExpectFrameSourceConforms(*frames, f);
  }
  ShutdownRos();
}

// decant-sim-node with `node_flags` and one `decant-cli pour --backend ros` against it.
struct SimNodePour {
  testing::TempDir tmp;
  std::optional<testing::LocalRosMaster> master;
  std::optional<testing::Child> node;

  explicit SimNodePour(const std::string& node_flags) {
    master.emplace(tmp.path());
    node.emplace(std::string(DECANT_SIM_NODE_PATH) +
                 " --container small_bowl --initial-ml 350 --seed 11 --real-time-factor 1 " +
                 node_flags + " > " + (tmp / "node.log").string() + " 2>&1");
    // The pour starts once the node has set /use_sim_time, so that it runs on the node's clock.
    if (!master->WaitForParam("/decant/rig", 15.0))
      ADD_FAILURE() << "decant-sim-node never set /decant/rig (" << (tmp / "node.log") << ")";
  }
  std::string PourCommand(const std::string& flags = "") const {
    return "pour --backend ros --container small_bowl --target-ml 150 --initial-ml 350 --out " +
           (tmp / "pour").string() + " --ros-timeout-s 150 --json " + flags;
  }
  // The last recorded tilt of the cup (control.csv's tilt_rad), in degrees.
  double FinalTiltDeg() const {
    return testing::CsvTable::Read(tmp / "pour" / "control.csv").LastNumber("tilt_rad") * 180.0 /
           M_PI;
  }
};

TEST(RosBackend, PoursThroughBaxtersTopicsAgainstTheSimulatedNode) {
  SimNodePour rig("");
  ASSERT_TRUE(rig.master->up()) << "the ROS master did not come up on " << rig.master->uri();
  const auto r = testing::RunCli(rig.PourCommand());
  ASSERT_EQ(r.status, 0) << r.out;
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["stop_reason"], "target reached");
  ASSERT_TRUE(j["actual_ml"].is_number()) << "no scale reading came over /decant/scale_ml";
  EXPECT_LT(std::abs(j["actual_ml"].get<double>() - 150.0), 25.0) << r.out;
  EXPECT_GT(j["max_tilt_deg"].get<double>(), 74.0);
  // The pour was recorded from the ROS topics, on the node's /clock.
  const auto report = dataset::CheckSequence(rig.tmp / "pour");
  EXPECT_TRUE(report.ok()) << (report.problems.empty() ? "" : report.problems.front());
  const dataset::SequenceReader reader(rig.tmp / "pour");
  EXPECT_GT(reader.frame_count(), 100);
  EXPECT_EQ(reader.meta().source, "sim");  // the rig parameter says it is the simulator
  EXPECT_FALSE(reader.meta().sensor_noise.has_value());  // but its frames came as they were seen
}

// A colour-only rig (decant-sim-node --no-thermal: /decant/rig names no thermal camera, nothing is
// published on the thermal topic) pours with the model-free estimator over the RGB and depth
// topics alone; when its images stop, the stop reason names those two streams and no other.
TEST(RosBackend, AColourOnlyRigPoursModelFreeOverTheColourTopicsAlone) {
  SimNodePour rig("--no-thermal --fault-frames-stop-s 6");
  ASSERT_TRUE(rig.master->up());
  const auto r = testing::RunCli(rig.PourCommand("--estimator model-free"));
  ASSERT_EQ(r.status, 0) << r.out;
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_TRUE(j["error"].get<std::string>().empty()) << r.out;
  EXPECT_TRUE(j["safety_stop"].get<bool>()) << r.out;
  const std::string reason = j["stop_reason"];
  EXPECT_THAT(reason, ::testing::HasSubstr("frames stopped"));
  EXPECT_THAT(reason, ::testing::HasSubstr("rgb (/camera/rgb/image_raw), depth ("));
  EXPECT_THAT(reason, ::testing::Not(::testing::HasSubstr("thermal")));
  EXPECT_LT(std::abs(rig.FinalTiltDeg()), 2.0);
  const dataset::SequenceReader reader(rig.tmp / "pour");
  EXPECT_FALSE(reader.meta().has_thermal);
  EXPECT_GT(reader.frame_count(), 30);
  EXPECT_FALSE(std::filesystem::exists(rig.tmp / "pour" / "thermal"));
  EXPECT_TRUE(dataset::CheckSequence(rig.tmp / "pour").ok());
}

TEST(RosFaults, AThermalCameraThatStallsStopsThePourUprightAndNamesTheTopic) {
  SimNodePour rig("--fault thermal-stall --fault-after-s 3");
  ASSERT_TRUE(rig.master->up());
  const auto r = testing::RunCli(rig.PourCommand());
  ASSERT_EQ(r.status, 0) << r.out;
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_TRUE(j["safety_stop"].get<bool>());
  const std::string reason = j["stop_reason"];
  EXPECT_THAT(reason, ::testing::HasSubstr("frames stopped"));
  EXPECT_THAT(reason, ::testing::HasSubstr("thermal (/thermal/image_raw) silent for"));
  EXPECT_THAT(reason, ::testing::HasSubstr("rgb, depth arriving"));
  EXPECT_GT(j["max_tilt_deg"].get<double>(), 20.0);
  EXPECT_LT(std::abs(rig.FinalTiltDeg()), 2.0);
  EXPECT_TRUE(dataset::CheckSequence(rig.tmp / "pour").ok());
}

TEST(RosFaults, ARobotThatFaultsMidPourEndsThePourAndSaysHowTheCupWasLeft) {
  SimNodePour rig("--fault robot-error --fault-after-s 3");
  ASSERT_TRUE(rig.master->up());
  const auto r = testing::RunCli(rig.PourCommand("--robot-lost-s 2"));
  ASSERT_EQ(r.status, 0) << r.out;
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_TRUE(j["safety_stop"].get<bool>());
  EXPECT_THAT(j["stop_reason"].get<std::string>(),
              ::testing::HasSubstr("robot fault: robot reports an error"));
  // Nothing re-enables a robot: the cup stays where the fault left it, and the outcome says so.
  EXPECT_THAT(j["error"].get<std::string>(), ::testing::HasSubstr("turn it upright by hand"));
  EXPECT_GT(rig.FinalTiltDeg(), 20.0);
  EXPECT_TRUE(dataset::CheckSequence(rig.tmp / "pour").ok());
}

TEST(RosFaults, AClockThatJumpsBackStopsThePourUprightAndKeepsTheRecordingInTimeOrder) {
  SimNodePour rig("--fault clock-back --fault-after-s 3");
  ASSERT_TRUE(rig.master->up());
  const auto r = testing::RunCli(rig.PourCommand());
  ASSERT_EQ(r.status, 0) << r.out;
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_TRUE(j["safety_stop"].get<bool>());
  // The node's clock jumps back 5 s. Seen from the engine loop's own times that is 5 s less one
  // loop's step (4.97 s); seen from two joint states' stamps, when one stamped after the jump
  // arrives first (Engine.AJointStateThatJumpsBackBeforeTheClockIsTheClockJumpingBack), 5 s less
  // the few milliseconds between them. Either may come first.
  const std::string reason = j["stop_reason"].get<std::string>();
  std::smatch jump;
  ASSERT_TRUE(std::regex_search(reason, jump, std::regex("clock jumped back ([0-9.]+) s")))
      << reason;
  EXPECT_GT(std::stod(jump[1].str()), 4.8) << reason;
  EXPECT_LE(std::stod(jump[1].str()), 5.0) << reason;
  EXPECT_LT(std::abs(rig.FinalTiltDeg()), 2.0);
  // Frames before and after the jump, in one increasing time line.
  const auto report = dataset::CheckSequence(rig.tmp / "pour");
  ASSERT_TRUE(report.ok()) << report.problems.front();
  EXPECT_GT(dataset::SequenceReader(rig.tmp / "pour").frame_count(), 4 * 30);
}

// ROS1's topics run peer to peer once connected: a master that dies mid-pour, and comes back,
// does not disturb a pour under way.
TEST(RosFaults, AMasterThatDiesMidPourAndComesBackDoesNotDisturbIt) {
  SimNodePour rig("");
  ASSERT_TRUE(rig.master->up());
  auto pour = std::async(std::launch::async, [&] { return testing::RunCli(rig.PourCommand()); });
  // Once the pour records (the container is located and the wrist moves), the master goes.
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(90);
  while (!std::filesystem::exists(rig.tmp / "pour" / "control.csv") &&
         std::chrono::steady_clock::now() < deadline)
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  ASSERT_TRUE(std::filesystem::exists(rig.tmp / "pour" / "control.csv"));
  std::this_thread::sleep_for(std::chrono::seconds(2));
  rig.master->Kill();
  EXPECT_FALSE(rig.master->Answers()) << "the master is still up";
  std::this_thread::sleep_for(std::chrono::seconds(3));
  ASSERT_TRUE(rig.master->Start());
  const auto r = pour.get();
  ASSERT_EQ(r.status, 0) << r.out;
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["stop_reason"], "target reached") << r.out;
  EXPECT_FALSE(j["safety_stop"].get<bool>());
  ASSERT_TRUE(j["actual_ml"].is_number());
  EXPECT_LT(std::abs(j["actual_ml"].get<double>() - 150.0), 25.0) << r.out;
  EXPECT_TRUE(dataset::CheckSequence(rig.tmp / "pour").ok());
}

// `seq` exported to NAME.bag, then imported into NAME: import-bag's result.
testing::CliResult ThroughABag(const std::filesystem::path& seq, const std::filesystem::path& out) {
  const std::string bag = out.string() + ".bag";
  const auto exported = testing::RunCli("export-bag " + seq.string() + " --out " + bag);
  if (exported.status != 0) return exported;
  return testing::RunCli("import-bag " + bag + " --out " + out.string() + " --json");
}

TEST(RosBag, ASequenceSurvivesARoundTripThroughABag) {
  testing::TempDir tmp;
  ASSERT_EQ(testing::RunCli("sim record --container small_bowl --initial-ml 350 --target-ml 150 "
                            "--seconds 1 --seed 3 --out " +
                            (tmp / "seq").string())
                .status,
            0);
  const auto r = ThroughABag(tmp / "seq", tmp / "back");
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

  // A pour's recording names its noise run by run (format 3): the bag carries its frames as read,
  // and names neither the noise nor the runs.
  nlohmann::json meta = nlohmann::json::parse(testing::ReadBytes(tmp / "seq" / "meta.json"));
  meta["format_version"] = 3;
  meta["sensor_noise_runs"] = nlohmann::json::parse("[[0, 0], [20, null], [21, 21]]");
  testing::WriteText(tmp / "seq" / "meta.json", meta.dump(2));
  const dataset::SequenceReader runs(tmp / "seq");
  const auto again = ThroughABag(tmp / "seq", tmp / "runs_back");
  ASSERT_EQ(again.status, 0) << again.out;
  const dataset::SequenceReader c(tmp / "runs_back");
  EXPECT_FALSE(c.meta().sensor_noise.has_value());
  EXPECT_FALSE(c.meta().sensor_noise_runs.has_value());
  EXPECT_EQ(c.meta().format_version, 2);  // the lowest that holds it
  for (int i : {0, 20, 21}) {
    const auto fr = runs.ReadFrame(i), fc = c.ReadFrame(i);
    EXPECT_EQ(cv::norm(fr.rgb, fc.rgb, cv::NORM_INF), 0.0) << i;
    EXPECT_EQ(cv::norm(fr.thermal, fc.thermal, cv::NORM_INF), 0.0) << i;
  }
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
