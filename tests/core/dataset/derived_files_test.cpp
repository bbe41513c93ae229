// The files later stages add to a sequence (control.csv, estimates, groundtruth.csv,
// labels.json, detections): what each writer writes, each reader reads back, by the header's names,
// and what a malformed or older file gets.
#include "decant/dataset/derived_files.h"

#include <gtest/gtest.h>

#include <cmath>

#include <opencv2/core.hpp>

#include "decant/base/error.h"
#include "support/test_support.h"

namespace decant::dataset {
namespace {

namespace fs = std::filesystem;
using testing::TempDir;
using testing::WriteText;

ControlRow Tick(int frame, double time_s, const std::string& phase) {
  ControlRow r;
  r.frame = frame;
  r.time_s = time_s;
  r.has_frame = frame >= 0;
  r.phase = phase;
  r.target_ml = 150.0;
  r.estimate_ml = 42.25;
  r.spread_ml = 3.5;
  r.valid = true;
  r.skipped = frame == 0;
  r.tilt_rad = 1.23456;
  r.command_rad_s = -0.5;
  r.error_ml = 107.75;
  r.estimate_rate_ml_s = 12.125;
  r.predicted_ml = 60.5;
  r.filter_ml = 43.0;
  return r;
}

TEST(ControlLog, ReadsBackEveryColumnAsWrittenAndKeepsReasonsInOneCell) {
  TempDir tmp;
  {
    ControlLogWriter log(tmp.path());
    log.Append(Tick(-1, 0.0, "pre-tilt"));
    log.Append(Tick(0, 0.0333, "pouring"));
    ControlRow stop = Tick(1, 0.0667, "returning");
    stop.stop_reason = "target reached, 150 ml\nof 150";
    log.Append(stop);
  }
  const std::vector<ControlRow> rows = ReadControlLog(tmp.path());
  ASSERT_EQ(rows.size(), 3u);
  EXPECT_EQ(rows[0].frame, -1);
  EXPECT_FALSE(rows[0].has_frame);
  EXPECT_EQ(rows[1].phase, "pouring");
  EXPECT_TRUE(rows[1].has_frame);
  EXPECT_TRUE(rows[1].skipped);
  EXPECT_FALSE(rows[2].skipped);
  EXPECT_DOUBLE_EQ(rows[1].time_s, 0.0333);
  EXPECT_DOUBLE_EQ(rows[1].estimate_ml, 42.25);
  EXPECT_DOUBLE_EQ(rows[1].tilt_rad, 1.23456);
  EXPECT_DOUBLE_EQ(rows[1].command_rad_s, -0.5);
  EXPECT_DOUBLE_EQ(rows[1].estimate_rate_ml_s, 12.125);
  EXPECT_DOUBLE_EQ(rows[1].filter_ml, 43.0);
  EXPECT_EQ(rows[2].stop_reason, "target reached; 150 ml;of 150");
}

TEST(ControlLog, AnOlderFileWithFewerColumnsReadsAndAKilledWritersLastLineIsDropped) {
  TempDir tmp;
  WriteText(tmp / "control.csv",
            "time_s,frame,phase,target_ml,estimate_ml\n"  // another order: read by name
            "0,0,pre-tilt,100,0\n"
            "0.0333,1,pouring,100,9.5\n"
            "0.0667,2,pour");
  const std::vector<ControlRow> rows = ReadControlLog(tmp.path());
  ASSERT_EQ(rows.size(), 2u);
  EXPECT_EQ(rows[1].frame, 1);
  EXPECT_DOUBLE_EQ(rows[1].time_s, 0.0333);
  EXPECT_DOUBLE_EQ(rows[1].estimate_ml, 9.5);
  EXPECT_EQ(rows[1].stop_reason, "");
  EXPECT_FALSE(rows[1].valid);
  // Cut inside its last cell, a row has all its cells and a wrong number: no newline, no row.
  WriteText(tmp / "control.csv",
            "frame,time_s,phase,target_ml,estimate_ml\n0,0,pre-tilt,100,0\n1,0.0333,pouring,100,9");
  EXPECT_EQ(ReadControlLog(tmp.path()).size(), 1u);
}

TEST(ControlLog, RefusesWhatItCannotReadNamingTheFileLineAndCell) {
  TempDir tmp;
  EXPECT_THROW_WITH(ReadControlLog(tmp.path()), InputError, "control.csv", "not a pour recording?");
  const auto refused = [&](const std::string& text, const char* why) {
    WriteText(tmp / "control.csv", text);
    EXPECT_THROW_WITH(ReadControlLog(tmp.path()), InputError, "control.csv", why);
  };
  refused("frame,time_s,target_ml,estimate_ml\n", "no column 'phase'");
  refused("frame,time_s,phase,target_ml,estimate_ml,valid\n0,0,pouring,1,1,yes\n1,0,done,1,1,1\n",
          "line 2, valid 'yes': expected 0 or 1");
  refused("frame,time_s,phase,target_ml,estimate_ml\n0,0,pouring,1,1\n\n1,0,done,1,1\n",
          "line 3: an empty row");
  refused("frame,time_s,phase,target_ml,estimate_ml\n-2,0,pouring,1,1\n",
          "frame '-2': expected a frame index");
}

TEST(Estimates, TheEnginesAndTheOfflineWritersWriteTheSameBytesThatReadBackExactly) {
  TempDir tmp;
  const std::vector<EstimateRow> rows = {{0, 0.0, 0.0, 10.0, true},
                                         {1, 1.0 / 30.0, 12.345678901234, 2.0 / 3.0, false}};
  {
    EstimatesWriter live(tmp / "a", "model-free-live");
    for (const EstimateRow& r : rows)
      live.Append(r);
    EXPECT_EQ(live.path(), tmp / "a" / "estimates" / "model-free-live.csv");
  }
  const fs::path offline = WriteEstimates(tmp / "b", "model-free-live", rows);
  EXPECT_EQ(testing::ReadBytes(offline),
            testing::ReadBytes(tmp / "a" / "estimates" / "model-free-live.csv"));
  const std::vector<EstimateRow> back = ReadEstimates(offline);
  ASSERT_EQ(back.size(), 2u);
  EXPECT_EQ(back[1].time_s, 1.0 / 30.0);  // the shortest digits that read back the same double
  EXPECT_EQ(back[1].estimate_ml, 12.345678901234);
  EXPECT_EQ(back[1].spread_ml, 2.0 / 3.0);
  EXPECT_TRUE(back[0].skipped);
  EXPECT_FALSE(back[1].skipped);

  WriteEstimates(tmp / "b", "model-based-thermal", rows);
  EXPECT_EQ(EstimateNames(tmp / "b"),
            (std::vector<std::string>{"model-based-thermal", "model-free-live"}));
  EXPECT_TRUE(EstimateNames(tmp / "none").empty());
}

TEST(Estimates, RowsOutOfOrderAreRefusedSoThatRowIAlwaysIsFrameI) {
  TempDir tmp;
  WriteText(tmp / "e.csv", "index,time_s,estimate_ml\n0,0,1\n2,0.1,2\n");
  EXPECT_THROW_WITH(ReadEstimates(tmp / "e.csv"), InputError, "e.csv",
                    "line 3, index 2: expected 1");
}

TEST(GroundTruth, WritesAndReadsEveryFrameByTheColumnsNames) {
  TempDir tmp;
  WriteGroundTruth(tmp.path(), {{0, 0.0, 0.0, 0.5}, {1, 1.0 / 30.0, 20.0, 21.25}});
  const std::vector<GroundTruthRow> rows = ReadGroundTruth(tmp.path());
  ASSERT_EQ(rows.size(), 2u);
  EXPECT_EQ(rows[1].time_s, 1.0 / 30.0);
  EXPECT_EQ(rows[1].viterbi_ml, 20.0);
  EXPECT_EQ(ReadGroundTruthVolumes(tmp.path()), (std::vector<double>{0.5, 21.25}));
  // By name, not by position: a column added after volume_ml is not taken for the volume.
  WriteText(tmp / "groundtruth.csv",
            "index,time_s,volume_ml,viterbi_ml,note_ml\n0,0,0.5,0,99\n1,0.0333,21.25,20,98\n");
  EXPECT_EQ(ReadGroundTruthVolumes(tmp.path()), (std::vector<double>{0.5, 21.25}));
  WriteText(tmp / "groundtruth.csv", "index,time_s,viterbi_ml,volume_ml\n");
  EXPECT_TRUE(ReadGroundTruthVolumes(tmp.path()).empty());
}

TEST(GroundTruth, RefusesAMissingFileOrARowWithoutAVolume) {
  TempDir tmp;
  EXPECT_THROW_WITH(ReadGroundTruthVolumes(tmp.path()), InputError, "groundtruth.csv",
                    "run `decant-cli groundtruth` first");
  const std::pair<const char*, const char*> bad[] = {
      {"1,0.03,20,", "volume_ml '': expected a number"},
      {"1,0.03,20,abc", "volume_ml 'abc': expected a number"},
      {"1,0.03,20,nan", "volume_ml 'nan': expected a volume"},
      {"1,0.03,20,inf", "volume_ml 'inf': expected a volume"},
      {"", "line 3: an empty row"}};
  for (const auto& [row, why] : bad) {
    WriteText(tmp / "groundtruth.csv",
              std::string("index,time_s,viterbi_ml,volume_ml\n0,0,0,1\n") + row + "\n2,0,0,3\n");
    EXPECT_THROW_WITH(ReadGroundTruthVolumes(tmp.path()), InputError, "groundtruth.csv", why);
  }
  WriteText(tmp / "groundtruth.csv", "index,time_s,viterbi_ml\n0,0,0\n");
  EXPECT_THROW_WITH(ReadGroundTruthVolumes(tmp.path()), InputError, "no column 'volume_ml'");
}

TEST(LabelsProvenance, RoundTripsAndReadsAFileThatPredatesItsNewerFields) {
  TempDir tmp;
  EXPECT_FALSE(ReadLabelsProvenance(tmp.path()).has_value());
  LabelsProvenance p;
  p.method = "thermal adaptive threshold";
  p.fraction = 0.5;
  p.offset_c = 4.0;
  p.min_contrast_c = 2.5;
  p.calibration = "calibration.yaml";
  p.region = "located container";
  p.frames = 446;
  WriteLabelsProvenance(LabelsDir(tmp.path()), p);
  const auto back = ReadLabelsProvenance(tmp.path());
  ASSERT_TRUE(back.has_value());
  EXPECT_EQ(back->ToJson(), p.ToJson());
  EXPECT_FALSE(back->stream_filter_px.has_value());

  WriteText(tmp / "labels" / "labels.json", R"({"method": "thermal", "fraction": 0.4})");
  const auto old = ReadLabelsProvenance(tmp.path());
  ASSERT_TRUE(old.has_value());
  EXPECT_EQ(old->calibration, "");
  EXPECT_DOUBLE_EQ(old->fraction, 0.4);
  WriteText(tmp / "labels" / "labels.json", R"({"fraction": "half"})");
  EXPECT_THROW_WITH(ReadLabelsProvenance(tmp.path()), InputError, "labels.json",
                    "'fraction' is not a number");
  WriteText(tmp / "labels" / "labels.json", "{");
  EXPECT_THROW_WITH(ReadLabelsProvenance(tmp.path()), InputError, "labels.json");
}

TEST(Detections, AFolderReadsOnlyOnceItsRunFinishedAndRoundTripsItsProvenance) {
  TempDir tmp;
  EXPECT_TRUE(DetectionNames(tmp.path()).empty());
  EXPECT_THROW_WITH(ReadDetectionsProvenance(tmp.path(), "lstm"), InputError, "no detections",
                    "decant-cli detect");
  const auto frame = [](int i) { return cv::Mat(6, 8, CV_8UC1, cv::Scalar(20 * i + 1)); };
  {
    DetectionsWriter w(tmp.path(), "lstm");
    for (int i = 0; i < 3; ++i)
      w.Write(i, frame(i));
    EXPECT_THROW_WITH(w.Write(4, frame(4)), InputError, "expected frame 3");
    EXPECT_THROW_WITH(w.Write(3, cv::Mat(6, 8, CV_32FC1)), InputError, "8-bit, one channel");
    EXPECT_FALSE(HasDetections(tmp.path(), "lstm"));  // unfinished: not read
    EXPECT_TRUE(DetectionNames(tmp.path()).empty());
    DetectionsProvenance p;
    p.model = "ignored: the writer's";
    p.model_info = {{"arch", "lstm"}};
    p.roi = cv::Rect(10, 20, 160, 120);
    p.ms_per_frame = 7.5;
    w.Finish(p);
  }
  EXPECT_EQ(DetectionNames(tmp.path()), std::vector<std::string>{"lstm"});
  for (int i = 0; i < 3; ++i)
    EXPECT_EQ(cv::norm(ReadDetection(tmp.path(), "lstm", i), frame(i), cv::NORM_INF), 0.0) << i;
  EXPECT_THROW_WITH(ReadDetection(tmp.path(), "lstm", 3), InputError, "000003.png");
  const DetectionsProvenance back = ReadDetectionsProvenance(tmp.path(), "lstm");
  EXPECT_EQ(back.model, "lstm");
  EXPECT_EQ(back.frames, 3);
  EXPECT_EQ(back.roi, cv::Rect(10, 20, 160, 120));
  EXPECT_EQ(back.model_info["arch"], "lstm");
  EXPECT_EQ(back.encoding, kDetectionsEncoding);
  EXPECT_DOUBLE_EQ(back.ms_per_frame, 7.5);

  // A new run over the same model is unfinished until it finishes, whatever the old one was.
  DetectionsWriter again(tmp.path(), "lstm");
  EXPECT_FALSE(HasDetections(tmp.path(), "lstm"));
  WriteText(DetectionsProvenancePath(tmp.path(), "lstm"), R"({"roi": [1, 2, 3]})");
  EXPECT_THROW_WITH(ReadDetectionsProvenance(tmp.path(), "lstm"), InputError, "detections.json",
                    "'roi' is not [x, y, width, height]");
  WriteText(DetectionsProvenancePath(tmp.path(), "lstm"), R"({"frames": 2.5})");
  EXPECT_THROW_WITH(ReadDetectionsProvenance(tmp.path(), "lstm"), InputError,
                    "'frames' is not an integer");
}

}  // namespace
}  // namespace decant::dataset
