// The pour recorder: what a pour hands it lands in the sequence's files (frames numbered and
// in time order, the live labels and their provenance, the estimates, control.csv, the outcome in
// meta.json), and a pour that ends without Finish, or a recording that cannot open, loses nothing
// that was there.
#include "decant/dataset/pour_recorder.h"

#include <gtest/gtest.h>

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include "decant/base/error.h"
#include "decant/sensors/image_file.h"
#include "small_sequence.h"
#include "support/test_support.h"

namespace decant::dataset {
namespace {

namespace fs = std::filesystem;
using testing::TempDir;
using testing::WriteText;
using testing_small::SmallFrame;
using testing_small::SmallMeta;

EstimateRow Estimate(double ml) {
  EstimateRow e;
  e.estimate_ml = ml;
  e.spread_ml = 2.0;
  return e;
}

ControlRow Tick(double time_s, const std::string& phase, bool has_frame) {
  ControlRow r;
  r.frame = 99;  // the recorder's to set
  r.time_s = time_s;
  r.has_frame = has_frame;
  r.phase = phase;
  r.target_ml = 150.0;
  return r;
}

TEST(PourRecorder, PutsEachThingInItsFileNumberedAndInTimeOrder) {
  TempDir tmp;
  WriteText(tmp / "rig.yaml", "%YAML:1.0\n---\nanything: 1\n");
  PourRecorderOptions o;
  o.calibration = tmp / "rig.yaml";
  o.labels.emplace();
  o.labels->method = "thermal adaptive threshold, live (the engine's detector)";
  o.labels->stream_filter_px = 3;
  o.estimates_name = "model-based-thermal-live";
  const fs::path seq = tmp / "pour";
  const cv::Mat label(24, 32, CV_8UC1, cv::Scalar(255));
  {
    PourRecorder r(seq, SmallMeta(), o);
    r.AddControl(Tick(0.0, "pre-tilt", false));
    // Two frames that reached the loop together (the same time) are recorded 1 ms apart.
    const double times[] = {0.0, 0.0333, 0.0333, 0.1};
    for (int i = 0; i < 4; ++i) {
      sensors::Frame f = SmallFrame(i);
      f.index = 40 + i;  // a source's own numbering is not the recording's
      EXPECT_EQ(r.AddFrame(f, times[i], i % 2 == 1 ? label : cv::Mat(), Estimate(10.0 * i)), i);
      r.AddControl(Tick(times[i] + 0.01, "pouring", true));
    }
    r.AddControl(Tick(0.2, "returning", false));
    EXPECT_EQ(r.frames(), 4);
    r.Finish({{"stop_reason", "target reached"}}, 140.0);
  }
  const SequenceReader reader(seq);
  ASSERT_EQ(reader.frame_count(), 4);
  const double recorded[] = {0.0, 0.0333, 0.0343, 0.1};
  for (int i = 0; i < 4; ++i) {
    const sensors::Frame f = reader.ReadFrame(i);
    EXPECT_EQ(f.index, i);
    EXPECT_NEAR(f.time_s, recorded[i], 1e-9) << i;
    EXPECT_EQ(cv::norm(f.rgb, SmallFrame(i).rgb, cv::NORM_INF), 0.0) << i;
  }
  EXPECT_EQ(reader.meta().producer["outcome"]["stop_reason"], "target reached");
  EXPECT_EQ(reader.meta().producer["outcome"]["retimed_frames"], 1);
  EXPECT_DOUBLE_EQ(reader.meta().target_ml, 140.0);
  EXPECT_EQ(reader.meta().calibration, "calibration.yaml");
  EXPECT_EQ(testing::ReadBytes(seq / "calibration.yaml"), testing::ReadBytes(tmp / "rig.yaml"));

  EXPECT_FALSE(fs::exists(LabelsDir(seq) / FrameFileName(0)));
  const cv::Mat back =
      sensors::ReadImage(LabelsDir(seq) / FrameFileName(3), cv::IMREAD_GRAYSCALE, "label");
  EXPECT_EQ(cv::norm(back, label, cv::NORM_INF), 0.0);
  const auto provenance = ReadLabelsProvenance(seq);
  ASSERT_TRUE(provenance.has_value());
  EXPECT_EQ(provenance->stream_filter_px, 3);

  const auto estimates = ReadEstimates(EstimatesPath(seq, "model-based-thermal-live"));
  ASSERT_EQ(estimates.size(), 4u);
  EXPECT_EQ(estimates[2].index, 2);
  EXPECT_NEAR(estimates[2].time_s, 0.0343, 1e-9);
  EXPECT_DOUBLE_EQ(estimates[3].estimate_ml, 30.0);

  const auto control = ReadControlLog(seq);
  ASSERT_EQ(control.size(), 6u);
  EXPECT_EQ(control.front().frame, -1);  // before the first frame
  EXPECT_EQ(control[1].frame, 0);
  EXPECT_EQ(control[4].frame, 3);
  EXPECT_EQ(control.back().frame, 3);  // ticks after the last frame name it
  EXPECT_EQ(control.back().phase, "returning");
}

TEST(PourRecorder, APourThatEndsWithoutFinishKeepsEveryQueuedFrame) {
  TempDir tmp;
  PourRecorderOptions o;
  o.max_queue = 200;  // AddFrame never waits: most frames are still queued when the recorder goes
  {
    PourRecorder r(tmp / "pour", SmallMeta(), o);
    for (int i = 0; i < 120; ++i)
      r.AddFrame(SmallFrame(i), i / 30.0, cv::Mat(), Estimate(i));
  }
  const SequenceReader reader(tmp / "pour");
  EXPECT_EQ(reader.frame_count(), 120);
  EXPECT_FALSE(reader.meta().producer.contains("outcome"));
  EXPECT_TRUE(EstimateNames(tmp / "pour").empty());  // none asked for
  EXPECT_TRUE(CheckSequence(tmp / "pour").ok());
}

TEST(PourRecorder, RefusesWhatItCannotRecordAndLeavesTheOldSequenceAsItWas) {
  TempDir tmp;
  {
    SequenceWriter w(tmp / "old", SmallMeta());
    w.Append(SmallFrame(0));
  }
  const std::string before = testing::ReadBytes(tmp / "old" / "meta.json");
  EXPECT_THROW_WITH(PourRecorder(tmp / "old", SmallMeta(), {}), InputError, "old");
  EXPECT_EQ(testing::ReadBytes(tmp / "old" / "meta.json"), before);
  EXPECT_EQ(SequenceReader(tmp / "old").frame_count(), 1);

  PourRecorderOptions o;
  o.calibration = tmp / "missing.yaml";
  EXPECT_THROW_WITH(PourRecorder(tmp / "new", SmallMeta(), o), InputError, "missing.yaml",
                    "cannot copy");

  o = {};
  o.max_queue = 0;
  EXPECT_THROW_WITH(PourRecorder(tmp / "no-queue", SmallMeta(), o), InputError, "max_queue");
  EXPECT_FALSE(fs::exists(tmp / "no-queue"));

  // A frame refused for its labels leaves no trace: the next one is frame 0, at its own time.
  o = {};
  o.labels.emplace();
  {
    PourRecorder r(tmp / "labels", SmallMeta(), o);
    EXPECT_THROW_WITH(r.AddFrame(SmallFrame(0), 0.5, cv::Mat(24, 32, CV_32FC1), Estimate(0)),
                      InputError, "labels must be 8-bit");
    EXPECT_EQ(r.frames(), 0);
    EXPECT_EQ(r.AddFrame(SmallFrame(1), 0.25, cv::Mat(), Estimate(0)), 0);
    r.Finish({}, 100.0);
  }
  const SequenceReader labels(tmp / "labels");
  ASSERT_EQ(labels.frame_count(), 1);
  EXPECT_DOUBLE_EQ(labels.ReadFrame(0).time_s, 0.25);
  EXPECT_EQ(labels.meta().producer["outcome"]["retimed_frames"], 0);
  // Labels need their provenance, or they would be labels nobody can say how were made.
  PourRecorder unlabelled(tmp / "unlabelled", SmallMeta(), {});
  EXPECT_THROW_WITH(unlabelled.AddFrame(SmallFrame(0), 0.0, cv::Mat(24, 32, CV_8UC1), Estimate(0)),
                    InputError, "without their provenance");
}

}  // namespace
}  // namespace decant::dataset
