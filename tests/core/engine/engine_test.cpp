// The engine in closed loop on the simulated rig, its commands and mailbox, and the faults it must
// survive: frames that stop, an estimate that turns NaN, a robot that stops answering. In every
// case the cup ends upright and the recording stays readable.
#include "decant/engine/engine.h"

#include <atomic>
#include <chrono>
#include <cmath>
#include <fstream>
#include <thread>

#include <gtest/gtest.h>

#include "decant/base/error.h"
#include "decant/dataset/sequence.h"
#include "decant/eval/pour_budget.h"
#include "decant/sim/closed_loop.h"
#include "decant/sim/record.h"
#include "decant/sim/world.h"
#include "support/csv_table.h"
#include "support/test_support.h"

namespace decant::engine {
namespace {

namespace fs = std::filesystem;
using testing::BuiltinContainer;
using testing::CsvTable;
constexpr double kDeg = M_PI / 180.0;

sim::ClosedLoopOptions Options(const fs::path& dir, double target_ml = 150.0) {
  sim::ClosedLoopOptions o;
  o.target = BuiltinContainer("tan_mug");
  o.source = BuiltinContainer("source_cup");
  o.initial_ml = 350.0;
  o.target_ml = target_ml;
  o.seed = 3;
  o.sequence = dir;
  return o;
}

TEST(Engine, PoursTheTargetInClosedLoopAndRecordsThePour) {
  testing::TempDir tmp;
  const auto r = sim::RunClosedLoopPour(Options(tmp / "pour"));
  EXPECT_EQ(r.outcome.error, "");
  EXPECT_EQ(r.outcome.stop_reason, "target reached");
  EXPECT_EQ(r.outcome.stop_cause, control::StopCause::kTargetReached);
  EXPECT_FALSE(r.outcome.safety_stop);
  EXPECT_LT(std::abs(r.error_ml), 20.0) << "poured " << r.actual_ml << " ml";
  EXPECT_LT(r.spilled_ml, 5.0);
  EXPECT_LT(std::abs(r.final_tilt_rad), 2.0 * kDeg);
  EXPECT_GT(r.outcome.max_tilt_rad, 74.0 * kDeg);
  EXPECT_LE(r.outcome.duration_s, 25.0 + 3.0);
  // The recording: a valid sequence, with the controller's state for every frame.
  const auto report = dataset::CheckSequence(tmp / "pour");
  EXPECT_TRUE(report.ok()) << (report.problems.empty() ? "" : report.problems.front());
  const dataset::SequenceReader reader(tmp / "pour");
  EXPECT_EQ(reader.meta().producer["controller"], "paper");
  EXPECT_EQ(reader.meta().producer["outcome"]["stop_reason"], "target reached");
  EXPECT_EQ(reader.meta().producer["outcome"]["stop_cause"], "target reached");
  EXPECT_EQ(reader.frame_count(), r.outcome.frames);
  // Simulated: stored noise-free, its noise named, every frame in one run.
  ASSERT_TRUE(reader.meta().sensor_noise.has_value());
  ASSERT_TRUE(reader.meta().sensor_noise_runs.has_value());
  ASSERT_EQ(reader.meta().sensor_noise_runs->size(), 1u);
  EXPECT_TRUE(reader.meta().sensor_noise_runs->front().noise_frame.has_value());
  const CsvTable control = CsvTable::Read(tmp / "pour" / "control.csv");
  ASSERT_GE(control.size() + 1, static_cast<std::size_t>(reader.frame_count()));
  EXPECT_TRUE(control.Has("phase"));
  EXPECT_EQ(control.At(0, "phase"), "pre-tilt");
  EXPECT_EQ(control.Last("phase"), "done");
  // The estimate written live reaches the target by the end.
  const CsvTable estimates =
      CsvTable::Read(tmp / "pour" / "estimates" / "model-based-thermal-live.csv");
  ASSERT_EQ(estimates.size(), static_cast<std::size_t>(reader.frame_count()));
  EXPECT_GT(estimates.LastNumber("estimate_ml"), 150.0 - 25.0);

  // The error budget: six signed parts that add up to the error, each from the recording.
  const std::optional<eval::PourBudget> b = eval::ComputePourBudget(tmp / "pour");
  ASSERT_TRUE(b.has_value());
  EXPECT_NEAR(b->error_ml, r.error_ml, 1e-9);
  EXPECT_NEAR(b->Sum(), b->error_ml, 1e-6);
  EXPECT_EQ(b->stop_reason, "target reached");
  EXPECT_DOUBLE_EQ(b->target_ml, 150.0);
  // The stop is the first row that is no longer pouring, and the estimate there had reached the
  // target (the paper's rule); the cup then took under two seconds to come upright.
  std::size_t stop = 0;
  while (control.At(stop, "phase") == "pre-tilt" || control.At(stop, "phase") == "pouring")
    ++stop;
  EXPECT_NEAR(b->stop_time_s, control.Number(stop, "time_s"), 1e-9);
  EXPECT_NEAR(b->estimate_at_stop_ml, control.Number(stop, "estimate_ml"), 1e-9);
  EXPECT_GE(b->stop_rule_ml, 0.0);
  const int stop_frame = static_cast<int>(control.Number(stop, "frame"));
  EXPECT_NEAR(b->truth_at_stop_ml, reader.record(stop_frame).truth->target_ml, 1e-9);
  EXPECT_GT(b->upright_time_s, b->stop_time_s);
  EXPECT_LT(b->upright_time_s - b->stop_time_s, 2.0);
  // Water was falling and running off the lip when it decided; none flows back up.
  EXPECT_GT(b->in_air_ml, 0.0);
  EXPECT_GE(b->turning_upright_ml, 0.0);
  EXPECT_GE(b->dripped_after_ml, -1e-9);
  EXPECT_LE(b->spilled_ml, 1e-9);

  // A recording without the engine's control.csv is refused by name.
  fs::remove(tmp / "pour" / "control.csv");
  try {
    (void)eval::ComputePourBudget(tmp / "pour");
    ADD_FAILURE() << "no control.csv, yet a budget";
  } catch (const InputError& e) {
    EXPECT_THAT(e.what(), ::testing::HasSubstr("control.csv"));
  }
}

TEST(Engine, FramesThatStopMidPourStopItAndTurnTheCupUpright) {
  testing::TempDir tmp;
  auto o = Options(tmp / "pour", 250.0);
  o.backend.faults.frames_stop_s = 6.0;
  const auto r = sim::RunClosedLoopPour(o);
  EXPECT_TRUE(r.outcome.safety_stop);
  EXPECT_THAT(r.outcome.stop_reason, ::testing::HasSubstr("frames stopped"));
  EXPECT_EQ(r.outcome.stop_cause, control::StopCause::kSafety);
  EXPECT_LT(std::abs(r.final_tilt_rad), 2.0 * kDeg);
  EXPECT_LT(r.actual_ml, 250.0 - 50.0);  // it did stop early
  EXPECT_TRUE(dataset::CheckSequence(tmp / "pour").ok());
  // The rows after the silence have no frame, and the last says the cup is upright.
  const CsvTable control = CsvTable::Read(tmp / "pour" / "control.csv");
  EXPECT_EQ(control.Last("has_frame"), "0");
  EXPECT_LT(std::abs(control.LastNumber("tilt_rad")), 2.0 * kDeg);
}

// The model-based estimator, until frame `from`; then an estimate that is NaN.
class NanAfter final : public VolumeEstimator {
 public:
  NanAfter(const PourSetup& s, int from) : inner_(MakeEstimator(s)), from_(from) {}
  estimation::Estimate Update(const cv::Mat& labels, const sensors::Frame& frame) override {
    estimation::Estimate e = inner_->Update(labels, frame);
    if (++frames_ > from_) {
      e.median_ml = e.mean_ml = e.spread_ml = std::nan("");
      e.valid = false;
    }
    return e;
  }
  const std::vector<double>& posterior() const override { return inner_->posterior(); }

 private:
  std::unique_ptr<VolumeEstimator> inner_;
  int from_;
  int frames_ = 0;
};

TEST(Engine, ANanEstimateStopsThePourAndTurnsTheCupUpright) {
  testing::TempDir tmp;
  auto o = Options(tmp / "pour", 250.0);
  o.parts.estimator = [](const PourSetup& s) { return std::make_unique<NanAfter>(s, 180); };
  const auto r = sim::RunClosedLoopPour(o);
  EXPECT_TRUE(r.outcome.safety_stop);
  EXPECT_EQ(r.outcome.stop_reason, "estimate lost");
  EXPECT_EQ(r.outcome.stop_cause, control::StopCause::kSafety);
  EXPECT_LT(std::abs(r.final_tilt_rad), 2.0 * kDeg);
  EXPECT_TRUE(dataset::CheckSequence(tmp / "pour").ok());
}

TEST(Engine, ADiskThatFillsMidPourStopsItSafelyAndKeepsWhatWasRecorded) {
  testing::TempDir tmp;
  const fs::path seq = tmp / "pour";
  // The disk "fills" at frame 80: once frame 20 is on disk, frame 80's RGB image is made to go
  // to /dev/full, which refuses every write with ENOSPC, as a full filesystem does.
  std::atomic<bool> done{false};
  std::thread filler([&] {
    while (!done && !fs::exists(seq / "rgb" / dataset::FrameFileName(20)))
      std::this_thread::sleep_for(std::chrono::milliseconds(1));
    if (!done)
      fs::create_symlink("/dev/full", seq / "rgb" / (dataset::FrameFileName(80) + ".partial"));
  });
  const auto r = sim::RunClosedLoopPour(Options(seq, 250.0));
  done = true;
  filler.join();
  EXPECT_TRUE(r.outcome.safety_stop);
  EXPECT_THAT(r.outcome.stop_reason, ::testing::HasSubstr("recording stopped"));
  EXPECT_THAT(r.outcome.stop_reason, ::testing::HasSubstr("disk full"));
  EXPECT_EQ(r.outcome.stop_cause, control::StopCause::kRecording);
  EXPECT_LT(std::abs(r.final_tilt_rad), 2.0 * kDeg);  // the cup is upright
  // Every frame written before the disk filled reads, and nothing after it was half-written.
  const auto check = dataset::CheckSequence(seq);
  EXPECT_TRUE(check.ok()) << (check.problems.empty() ? "" : check.problems.front());
  EXPECT_EQ(check.frames, 80);
  EXPECT_FALSE(fs::exists(seq / "rgb" / dataset::FrameFileName(80)));
}

TEST(Engine, ARobotThatStopsAnsweringStopsThePourAndIsTurnedUprightWhenBack) {
  testing::TempDir tmp;
  auto o = Options(tmp / "pour", 250.0);
  o.backend.faults.robot_silent_s = 6.0;
  o.backend.faults.robot_silent_for_s = 1.0;
  const auto r = sim::RunClosedLoopPour(o);
  EXPECT_TRUE(r.outcome.safety_stop);
  EXPECT_THAT(r.outcome.stop_reason, ::testing::HasSubstr("stopped answering"));
  EXPECT_LT(std::abs(r.final_tilt_rad), 2.0 * kDeg);
  EXPECT_TRUE(dataset::CheckSequence(tmp / "pour").ok());
}

TEST(Engine, ARobotThatDisablesItselfMidPourEndsThePourAndSaysHowTheCupWasLeft) {
  testing::TempDir tmp;
  auto o = Options(tmp / "pour", 250.0);
  o.backend.faults.robot_disabled_s = 6.0;
  o.backend.faults.robot_disabled_with_error = true;
  o.engine.robot_lost_s = 2.0;
  const auto r = sim::RunClosedLoopPour(o);
  EXPECT_TRUE(r.outcome.safety_stop);
  EXPECT_THAT(r.outcome.stop_reason, ::testing::HasSubstr("robot fault: robot reports an error"));
  EXPECT_EQ(r.outcome.stop_cause, control::StopCause::kRobotLost);
  // Nothing re-enables the robot, so nothing turned the cup: the outcome says how it was left.
  EXPECT_THAT(r.outcome.error, ::testing::HasSubstr("could not be moved for 2.0 s"));
  EXPECT_THAT(r.outcome.error, ::testing::HasSubstr("turn it upright by hand"));
  EXPECT_GT(r.final_tilt_rad, 20.0 * kDeg);
  EXPECT_LT(r.outcome.duration_s, 6.0 + 2.0 + 1.0);
  EXPECT_TRUE(dataset::CheckSequence(tmp / "pour").ok());
}

TEST(Engine, AClockThatJumpsBackStopsThePourUprightAndKeepsTheRecordingInTimeOrder) {
  testing::TempDir tmp;
  auto o = Options(tmp / "pour", 250.0);
  o.backend.faults.clock_back_s = 6.0;
  o.backend.faults.clock_back_by_s = 5.0;
  const auto r = sim::RunClosedLoopPour(o);
  EXPECT_TRUE(r.outcome.safety_stop);
  EXPECT_THAT(r.outcome.stop_reason, ::testing::HasSubstr("clock jumped back 4.9"));
  EXPECT_EQ(r.outcome.stop_cause, control::StopCause::kSafety);
  EXPECT_LT(std::abs(r.final_tilt_rad), 2.0 * kDeg);
  // The frames after the jump were recorded too, on a time line that never went back.
  const auto report = dataset::CheckSequence(tmp / "pour");
  ASSERT_TRUE(report.ok()) << report.problems.front();
  const dataset::SequenceReader reader(tmp / "pour");
  EXPECT_GT(reader.frame_count(), 7 * 30);
  EXPECT_GT(r.outcome.duration_s, 6.0);
  const CsvTable control = CsvTable::Read(tmp / "pour" / "control.csv");
  const std::vector<double> time_s = control.Numbers("time_s");
  for (std::size_t i = 1; i < time_s.size(); ++i)
    ASSERT_GE(time_s[i], time_s[i - 1]) << "row " << i;
}

// Over ROS the joint states and /clock come on their own connections: a joint state stamped after
// the jump can arrive before the clock jumps. That is the clock jumping back, not a robot that
// stopped answering (its stamp then lies the jump behind the clock's, for a frame or two).
TEST(Engine, AJointStateThatJumpsBackBeforeTheClockIsTheClockJumpingBack) {
  testing::TempDir tmp;
  auto o = Options(tmp / "pour", 250.0);
  o.backend.faults.clock_back_s = 6.0;
  o.backend.faults.clock_back_by_s = 5.0;
  o.backend.faults.clock_back_robot_lead_s = 0.1;  // three frames
  const auto r = sim::RunClosedLoopPour(o);
  EXPECT_TRUE(r.outcome.safety_stop);
  EXPECT_THAT(r.outcome.stop_reason, ::testing::HasSubstr("clock jumped back 4.97"));
  EXPECT_EQ(r.outcome.stop_cause, control::StopCause::kSafety);
  EXPECT_LT(std::abs(r.final_tilt_rad), 2.0 * kDeg);
  EXPECT_TRUE(dataset::CheckSequence(tmp / "pour").ok());
}

// A recording that cannot be opened (a sequence already there, no overwrite) ends the pour before
// anything moves, saying why; before, the engine located again on every frame and the pour ran
// until its watchdog's emergency stop.
TEST(Engine, ARecordingThatCannotOpenEndsThePourAtOnceAndSaysWhy) {
  testing::TempDir tmp;
  fs::create_directories(tmp / "pour");
  testing::WriteText(tmp / "pour" / "meta.json", "{}");
  const auto start = std::chrono::steady_clock::now();
  const auto r = sim::RunClosedLoopPour(Options(tmp / "pour", 150.0));
  EXPECT_EQ(r.outcome.stop_cause, control::StopCause::kRecording);
  EXPECT_THAT(r.outcome.error, ::testing::HasSubstr("already exists"));
  EXPECT_LT(r.final_tilt_rad, 1.0 * kDeg);  // nothing moved
  EXPECT_LT(std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count(), 30.0);
  EXPECT_EQ(testing::ReadBytes(tmp / "pour" / "meta.json"), "{}");  // what was there stays
}

TEST(Engine, RefusesAPourItCannotMake) {
  auto world = std::make_unique<sim::World>(sim::SimConfig{}, BuiltinContainer("tan_mug"),
                                            BuiltinContainer("source_cup"), 350.0, 1);
  sim::SimBackend backend(std::move(world));
  Engine engine(backend.frames(), backend.robot(), EngineOptions());
  auto request = std::make_shared<PourRequest>();
  EXPECT_THROW_WITH(engine.Post({Command::Type::kStartPour, request, 0.0}), InputError,
                    "target container");
  request->container = std::make_shared<geometry::Container>(BuiltinContainer("tan_mug"));
  request->target_ml = 5000.0;
  EXPECT_THROW_WITH(engine.Post({Command::Type::kStartPour, request, 0.0}), InputError, "capacity");
  EngineOptions bad;
  bad.controller = "bang-bang";
  EXPECT_THROW_WITH(Engine(backend.frames(), backend.robot(), bad), InputError, "bang-bang");
  // The estimator goes with its detector: a colour network's estimators need one, and the
  // thermal one reads thermal labels. Refused before any model is read.
  EngineOptions mismatched;
  mismatched.estimator = EstimatorKind::kModelBasedDetector;
  EXPECT_THROW_WITH(EngineOptions(mismatched).Validate(), InputError,
                    "estimator 'model-based-detector'", "detector 'thermal' is not one");
  mismatched.estimator = EstimatorKind::kModelFree;
  EXPECT_THROW_WITH(EngineOptions(mismatched).Validate(), InputError, "estimator 'model-free'");
}

TEST(Engine, TakesCommandsWhilePouringAndPublishesSnapshots) {
  auto world = std::make_unique<sim::World>(sim::SimConfig{}, BuiltinContainer("tan_mug"),
                                            BuiltinContainer("source_cup"), 350.0, 2);
  sim::SimBackend backend(std::move(world));
  Engine engine(backend.frames(), backend.robot(), EngineOptions());
  auto request = std::make_shared<PourRequest>();
  request->container = std::make_shared<geometry::Container>(BuiltinContainer("tan_mug"));
  request->target_ml = 250.0;
  engine.Post({Command::Type::kStartPour, request, 0.0});
  engine.Start();
  engine.WaitForFrames(120, 60.0);
  // A consumer holding a snapshot does not hold the loop.
  const auto held = engine.Latest();
  EXPECT_EQ(held->state, EngineState::kPouring);
  EXPECT_EQ(held->posterior.size(), 20u);
  EXPECT_FALSE(held->rgb.empty());
  EXPECT_FALSE(held->regions.empty());
  EXPECT_GT(held->stages.total_ms, 0.0);
  engine.Post({Command::Type::kSetTarget, nullptr, 200.0});
  engine.WaitForFrames(30, 60.0);
  const auto later = engine.Latest();
  EXPECT_GE(later->frame_index, held->frame_index + 30);
  EXPECT_DOUBLE_EQ(later->target_ml, 200.0);
  engine.Post({Command::Type::kStop, nullptr, 0.0});
  const auto outcome = engine.WaitForPours(1, 60.0);
  ASSERT_TRUE(outcome.has_value());
  EXPECT_EQ(outcome->stop_reason, "operator stop");
  EXPECT_EQ(outcome->stop_cause, control::StopCause::kOperator);
  EXPECT_DOUBLE_EQ(outcome->target_ml, 200.0);
  EXPECT_LT(std::abs(backend.world().tilt_rad()), 2.0 * kDeg);
  EXPECT_EQ(engine.Latest()->state, EngineState::kIdle);
}

}  // namespace
}  // namespace decant::engine
