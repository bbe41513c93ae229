// A recording played back as a live rig: its frame source and its robot keep the interfaces'
// contracts (backend_conformance.h); frames come in order on the recording's own clock, once or
// in laps, at the recorded pace when asked; the robot reports the recorded wrist and counts the
// commands it cannot act on.
#include "decant/dataset/playback.h"

#include <chrono>
#include <cmath>

#include <gtest/gtest.h>
#include <opencv2/core.hpp>

#include "decant/base/error.h"
#include "decant/sim/record.h"
#include "support/backend_conformance.h"
#include "support/fixtures.h"
#include "support/test_support.h"

namespace decant::dataset {
namespace {

namespace fs = std::filesystem;
using testing::TempDir;

// 0.3 s of the simulator's scripted pour (9 frames), with cameras a tenth the paper's.
fs::path RecordSmallPour(const fs::path& dir) {
  sim::RecordOptions r;
  r.config.rig.rgb = {64, 48, 57.03422, 57.03422, 31.5, 23.5};
  r.config.rig.thermal = {64, 52, 60.0, 60.0, 31.5, 25.5};
  r.target = testing::BuiltinContainer("small_bowl");
  r.source = testing::BuiltinContainer("source_cup");
  r.seconds = 0.3;
  r.seed = 4;
  r.out = dir;
  sim::RecordSequence(r);
  return dir;
}

// A recording of the first seconds of a pour planned for longer (RecordOptions::pour_seconds, as
// `bench latency` makes one) holds the same frames as the whole pour's first: the same wrist, the
// same images; without the plan, a pour as short as the recording tilts another way.
TEST(RecordSequence, TheFirstFramesOfALongerPourAreTheWholePoursFirst) {
  TempDir tmp;
  const auto record = [&](const std::string& name, double seconds, double pour_seconds) {
    sim::RecordOptions r;
    r.config.rig.rgb = {64, 48, 57.03422, 57.03422, 31.5, 23.5};
    r.config.rig.thermal = {64, 52, 60.0, 60.0, 31.5, 25.5};
    r.target = testing::BuiltinContainer("tan_mug");
    r.source = testing::BuiltinContainer("source_cup");
    r.seconds = seconds;
    r.pour_seconds = pour_seconds;
    r.seed = 1;
    r.out = tmp / name;
    sim::RecordSequence(r);
    return SequenceReader(tmp / name);
  };
  const SequenceReader whole = record("whole", 3.0, 0.0), first = record("first", 1.0, 3.0),
                       short_pour = record("short", 1.0, 0.0);
  ASSERT_EQ(first.frame_count(), 30);
  bool short_differs = false;
  for (int i = 0; i < first.frame_count(); ++i) {
    EXPECT_EQ(first.record(i).wrist_angle_rad, whole.record(i).wrist_angle_rad) << i;
    short_differs |= short_pour.record(i).wrist_angle_rad != whole.record(i).wrist_angle_rad;
  }
  EXPECT_TRUE(short_differs) << "the plan decides the tilt";
  const sensors::Frame a = first.ReadFrame(29), b = whole.ReadFrame(29);
  EXPECT_EQ(cv::norm(a.rgb, b.rgb, cv::NORM_INF), 0.0);
  EXPECT_EQ(cv::norm(a.thermal, b.thermal, cv::NORM_INF), 0.0);
  sim::RecordOptions bad;
  bad.target = testing::BuiltinContainer("tan_mug");
  bad.source = testing::BuiltinContainer("source_cup");
  bad.out = tmp / "bad";
  bad.seconds = 2.0;
  bad.pour_seconds = 1.0;
  EXPECT_THROW(bad.Validate(), InputError);
}

TEST(Playback, ASimulatedRecordingKeepsBothContractsAndPlaysInOrderOnItsOwnClock) {
  TempDir tmp;
  const fs::path seq = RecordSmallPour(tmp / "seq");
  {
    Playback playback(seq);
    testing::FrameSourceConformance frames;
    frames.frames = 9;
    frames.finite = true;
    testing::ExpectFrameSourceConforms(playback.frames(), frames);
    testing::RobotConformance robot;  // a recording cannot be moved: no `advance`
    robot.clock = &playback.frames().clock();
    testing::ExpectRobotInterfaceConforms(playback.robot(), robot);
  }
  // Frame by frame: the recorded frames, renumbered from 0, the clock at each one's stamp.
  Playback playback(seq);
  const SequenceReader& reader = playback.reader();
  ASSERT_EQ(reader.frame_count(), 9);
  EXPECT_EQ(playback.frames().rig().source, "sim");
  EXPECT_EQ(playback.frames().name(), "playback");
  int n = 0;
  while (auto f = playback.frames().Next(0.1)) {
    EXPECT_EQ(f->index, n);
    EXPECT_DOUBLE_EQ(f->time_s, reader.record(n).time_s);
    EXPECT_DOUBLE_EQ(playback.frames().clock().Now(), f->time_s);
    EXPECT_TRUE(f->truth.has_value());
    EXPECT_EQ(cv::norm(f->rgb, reader.ReadFrame(n).rgb, cv::NORM_INF), 0.0);
    ++n;
  }
  EXPECT_EQ(n, 9);
  EXPECT_TRUE(playback.frames().finished());
}

TEST(Playback, TheRobotReportsTheRecordedWristAndCountsTheCommandsItTakes) {
  TempDir tmp;
  testing::TinySequence s;
  s.frames = 4;
  s.wrist_rad_per_frame = 0.25;
  Playback playback(testing::WriteTinySequence(tmp / "seq", s));
  robot::RobotInterface& robot = playback.robot();
  EXPECT_EQ(robot.name(), "playback");
  EXPECT_FALSE(robot.State().enabled);
  EXPECT_TRUE(robot.Enable(0.0));
  EXPECT_TRUE(robot.State().enabled);
  for (int i = 0; i < 3; ++i)
    ASSERT_TRUE(playback.frames().Next(0.0).has_value());
  ASSERT_TRUE(robot.Wrist().has_value());
  EXPECT_DOUBLE_EQ(robot.Wrist()->position_rad, 0.5);  // frame 2's
  EXPECT_DOUBLE_EQ(robot.Wrist()->velocity_rad_s, 7.5);
  EXPECT_DOUBLE_EQ(robot.Wrist()->stamp_s, 2.0 / 30.0);
  robot.CommandWristVelocity(0.1);
  robot.CommandWristPosition(1.0);
  EXPECT_EQ(playback.commands_received(), 2);
  EXPECT_DOUBLE_EQ(playback.last_command_rad_s(), 0.1);
  EXPECT_THROW_WITH(robot.CommandWristVelocity(std::nan("")), InputError, "playback", "finite");
  EXPECT_EQ(playback.commands_received(), 2) << "a refused command was counted";
  robot.SafeStop();
  EXPECT_EQ(playback.last_command_rad_s(), 0.0);
  EXPECT_THROW_WITH(playback.frames().Next(-1.0), InputError, "playback", "timeout");
}

TEST(Playback, LoopsWithTimeGoingOnAndPreloadsTheSameFrames) {
  TempDir tmp;
  testing::TinySequence s;
  s.frames = 3;
  const fs::path seq = testing::WriteTinySequence(tmp / "seq", s);
  PlaybackOptions looping;
  looping.loop = true;
  looping.preload = true;
  Playback laps(seq, looping);
  testing::FrameSourceConformance endless;  // never finished: time and indices go on
  endless.frames = 7;
  testing::ExpectFrameSourceConforms(laps.frames(), endless);
  EXPECT_FALSE(laps.frames().finished());
  // The next lap's first frame comes one frame period after the last one: 3 laps of 3 frames.
  Playback again(seq, looping);
  std::optional<sensors::Frame> f;
  for (int i = 0; i < 7; ++i)
    f = again.frames().Next(0.0);
  ASSERT_TRUE(f.has_value());
  EXPECT_EQ(f->index, 6);
  EXPECT_NEAR(f->time_s, 6.0 / 30.0, 1e-9);
  const sensors::Frame from_disk = SequenceReader(seq).ReadFrame(0);
  EXPECT_EQ(cv::norm(f->rgb, from_disk.rgb, cv::NORM_INF), 0.0);
  EXPECT_EQ(cv::norm(f->thermal, from_disk.thermal, cv::NORM_INF), 0.0);
}

TEST(Playback, InRealTimeFramesComeAtTheRecordedPace) {
  TempDir tmp;
  testing::TinySequence s;
  s.frames = 3;
  PlaybackOptions paced;
  paced.real_time = true;
  Playback playback(testing::WriteTinySequence(tmp / "seq", s), paced);
  const auto t0 = std::chrono::steady_clock::now();
  int frames = 0;
  for (int i = 0; i < 10 && frames < 3; ++i)
    frames += playback.frames().Next(0.5).has_value();
  const double took = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  EXPECT_EQ(frames, 3);
  EXPECT_GE(took, 2.0 / 30.0 - 0.005);  // the last frame is 2/30 s into the recording
  EXPECT_LT(took, 1.0);
  // At the end, a wait is a wait: Next(0.05) returns nothing after about 0.05 s.
  const auto t1 = std::chrono::steady_clock::now();
  EXPECT_FALSE(playback.frames().Next(0.05).has_value());
  EXPECT_GE(std::chrono::duration<double>(std::chrono::steady_clock::now() - t1).count(), 0.04);
  EXPECT_TRUE(playback.frames().finished());
}

TEST(Playback, RefusesWhatIsNotASequenceAndDescribesTheRigItRecorded) {
  TempDir tmp;
  EXPECT_THROW_WITH(Playback(tmp / "none"), InputError, "none");
  testing::TinySequence s;
  const fs::path seq = testing::WriteTinySequence(tmp / "seq", s);
  const SequenceReader reader(seq);
  const sensors::RigDescription rig = RigOf(reader);
  EXPECT_EQ(rig.rgb.intrinsics.width, 32);
  EXPECT_EQ(rig.thermal.intrinsics.height, 24);
  EXPECT_EQ(rig.frame_rate_hz, reader.meta().frame_rate_hz);
  EXPECT_EQ(rig.source, "sim");
  EXPECT_EQ(rig.calibration, "") << "no calibration file in the sequence: none named";
  // And back into a meta: the same cameras and rate.
  SequenceMeta meta;
  ApplyRig(rig, &meta);
  EXPECT_EQ(meta.rgb.intrinsics.fx, reader.meta().rgb.intrinsics.fx);
  EXPECT_EQ(meta.thermal.X_WC.matrix(), reader.meta().thermal.X_WC.matrix());
  EXPECT_EQ(meta.has_thermal, reader.meta().has_thermal);
  EXPECT_EQ(meta.source, "sim");
}

}  // namespace
}  // namespace decant::dataset
