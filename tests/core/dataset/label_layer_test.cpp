#include "decant/dataset/label_layer.h"
#include "decant/sensors/image_file.h"

#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <fstream>
#include <random>
#include <thread>

#include <gtest/gtest.h>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "decant/base/error.h"
#include "decant/dataset/catalog.h"
#include "decant/dataset/label_export.h"
#include "decant/dataset/sequence.h"
#include "support/fixtures.h"
#include "support/test_support.h"

namespace decant::dataset {
namespace {

namespace fs = std::filesystem;

bool Same(const cv::Mat& a, const cv::Mat& b) {
  return a.size() == b.size() && a.type() == b.type() && cv::countNonZero(a != b) == 0;
}

TEST(CocoRle, RoundTripsRandomMasksAndCountsColumnMajor) {
  std::mt19937 rng(5);
  for (int k = 0; k < 20; ++k) {
    cv::Mat m(7 + k, 11 + 2 * k, CV_8UC1);
    for (int y = 0; y < m.rows; ++y)
      for (int x = 0; x < m.cols; ++x)
        m.at<uchar>(y, x) = (rng() % 3 == 0) ? 255 : 0;
    EXPECT_TRUE(Same(DecodeCocoRle(EncodeCocoRle(m)), m));
  }
  // A 2x2 mask with only the top-right pixel set: column-major runs are 2 zeros, 1 one, 1 zero.
  cv::Mat m = cv::Mat::zeros(2, 2, CV_8UC1);
  m.at<uchar>(0, 1) = 255;
  EXPECT_EQ(EncodeCocoRle(m)["counts"], nlohmann::json({2, 1, 1}));
  // A mask that starts set begins with an empty run of zeros.
  EXPECT_EQ(EncodeCocoRle(cv::Mat(2, 2, CV_8UC1, cv::Scalar(255)))["counts"],
            nlohmann::json({0, 4}));
  EXPECT_THROW_WITH(DecodeCocoRle({{"size", {2, 2}}, {"counts", {5}}}), InputError, "past");
}

// A tiny sequence: three frames of black images with labels, a scale reading of 42 ml at the end.
fs::path MakeSequence(const fs::path& dir) {
  testing::TinySequence s;
  s.last_scale_ml = 42.0;
  return testing::WriteTinySequence(dir, s);
}

// A label is written at one bit a pixel and reads back as the 8-bit mask it was; an 8-bit label
// (as written before) reads the same.
TEST(Labels, AreWrittenAtOneBitAPixelAndReadBackAsTheSameMask) {
  testing::TempDir dir;
  cv::RNG rng(5);
  cv::Mat mask(48, 64, CV_8UC1);
  rng.fill(mask, cv::RNG::UNIFORM, 0, 2);
  mask *= 255;
  mask.at<std::uint8_t>(3, 4) = 7;  // any other non-zero value is liquid
  cv::Mat want = mask.clone();
  want.at<std::uint8_t>(3, 4) = 255;
  WriteLabel(dir / "a.png", mask);
  EXPECT_TRUE(Same(ReadLabel(dir / "a.png", {64, 48}), want));
  std::ifstream png(dir / "a.png", std::ios::binary);
  char header[25];
  ASSERT_TRUE(png.read(header, sizeof header));
  EXPECT_EQ(header[24], 1) << "the PNG's bit depth";
  sensors::WriteImage(dir / "eight.png", want);
  EXPECT_TRUE(Same(ReadLabel(dir / "eight.png"), ReadLabel(dir / "a.png")));
  EXPECT_THROW(WriteLabel(dir / "b.png", cv::Mat(4, 4, CV_16UC1, cv::Scalar(1))), InputError);
  EXPECT_FALSE(fs::exists(dir / "b.png"));
  // A correction of the wrong kind leaves no trace, not even its folder.
  testing::TinySequence tiny;
  const fs::path seq = testing::WriteTinySequence(dir / "seq", tiny);
  EXPECT_THROW(LabelLayer(seq).Save(0, cv::Mat(24, 32, CV_16UC1, cv::Scalar(1)), "bad"),
               InputError);
  EXPECT_FALSE(fs::exists(seq / "labels_edited"));
}

TEST(LabelLayer, CorrectionsGoBesideTheOriginalsAndWin) {
  testing::TempDir tmp;
  const fs::path seq = MakeSequence(tmp / "seq");
  LabelLayer layer(seq);
  const cv::Mat original = layer.Original(1);
  ASSERT_FALSE(original.empty());
  EXPECT_FALSE(layer.IsEdited(1));
  cv::Mat corrected = original.clone();
  corrected.at<uchar>(20, 20) = 7;  // any non-zero value is stored as 255
  layer.Save(1, corrected, "test edit");
  EXPECT_TRUE(layer.IsEdited(1));
  EXPECT_EQ(layer.EditedFrames(), std::vector<int>{1});
  EXPECT_EQ(layer.Effective(1).at<uchar>(20, 20), 255);
  EXPECT_TRUE(Same(layer.Original(1), original));
  EXPECT_TRUE(Same(layer.Effective(0), layer.Original(0)));
  std::ifstream log(seq / "labels_edited" / "edits.jsonl");
  std::string line;
  ASSERT_TRUE(std::getline(log, line));
  const auto j = nlohmann::json::parse(line);
  EXPECT_EQ(j["frame"], 1);
  EXPECT_EQ(j["what"], "test edit");
  EXPECT_TRUE(j.contains("when"));
  // Autosaves come and go.
  layer.Autosave(2, original);
  EXPECT_EQ(layer.AutosavedFrames(), std::vector<int>{2});
  layer.Save(2, original, "saved");
  EXPECT_TRUE(layer.AutosavedFrames().empty());
  EXPECT_THROW_WITH(layer.Save(0, cv::Mat::zeros(3, 3, CV_16UC1), "bad"), InputError, "CV_8UC1");
  EXPECT_THROW_WITH(LabelLayer(tmp / "nowhere"), InputError, "not a directory");
}

TEST(LabelExport, CocoIndexMasksAndVolumesCarryTheCorrections) {
  testing::TempDir tmp;
  const fs::path seq = MakeSequence(tmp / "seq");
  LabelLayer layer(seq);
  cv::Mat corrected = cv::Mat::zeros(24, 32, CV_8UC1);
  cv::circle(corrected, {16, 12}, 5, cv::Scalar(255), cv::FILLED);
  layer.Save(0, corrected, "redrawn");
  const auto r = ExportCoco(seq, tmp / "coco.json");
  EXPECT_EQ(r.frames, 3);
  EXPECT_EQ(r.corrected_frames, 1);
  std::ifstream in(tmp / "coco.json");
  const auto coco = nlohmann::json::parse(in);
  ASSERT_EQ(coco["annotations"].size(), 3u);
  EXPECT_TRUE(Same(DecodeCocoRle(coco["annotations"][0]["segmentation"]), corrected));
  EXPECT_TRUE(Same(DecodeCocoRle(coco["annotations"][2]["segmentation"]), layer.Original(2)));
  EXPECT_EQ(coco["annotations"][0]["area"], cv::countNonZero(corrected));
  EXPECT_EQ(coco["categories"][0]["name"], "liquid");

  ExportIndexMasks(seq, tmp / "masks");
  const cv::Mat index =
      sensors::ReadImage(tmp / "masks" / FrameFileName(0), cv::IMREAD_UNCHANGED, "mask");
  double lo, hi;
  cv::minMaxLoc(index, &lo, &hi);
  EXPECT_EQ(lo, 0.0);
  EXPECT_EQ(hi, 1.0);
  EXPECT_EQ(cv::countNonZero(index), cv::countNonZero(corrected));

  const auto columns = ExportVolumesCsv(seq, tmp / "volumes.csv");
  EXPECT_EQ(columns, (std::vector<std::string>{"index", "time_s", "scale_ml"}));
  std::ifstream v(tmp / "volumes.csv");
  std::string header, row0, row1, row2;
  std::getline(v, header);
  std::getline(v, row0);
  std::getline(v, row1);
  std::getline(v, row2);
  EXPECT_EQ(header, "index,time_s,scale_ml");
  EXPECT_NE(row2.find("42"), std::string::npos);
}

TEST(LabelLayer, KillingASaveAtAnyMomentLeavesOnlyWholeFiles) {
  // A child saves and autosaves labels in a loop; it is killed (SIGKILL, as a crash or a power
  // cut would stop it) at twenty moments. Each time, every label file there reads whole: the old
  // one or the new one, never a torn PNG.
  testing::TempDir tmp;
  const auto seq = testing::WriteTinySequence(tmp / "seq");
  std::mt19937 rng(18);
  for (int round = 0; round < 20; ++round) {
    const pid_t child = fork();
    ASSERT_GE(child, 0);
    if (child == 0) {
      LabelLayer layer(seq);
      for (int i = 0;; ++i) {
        cv::Mat mask(24, 32, CV_8UC1, cv::Scalar(0));
        cv::rectangle(mask, cv::Rect(i % 20, 2, 8, 8), cv::Scalar(255), cv::FILLED);
        layer.Autosave(i % 3, mask);
        layer.Save(i % 3, mask, "loop");
      }
    }
    std::this_thread::sleep_for(std::chrono::microseconds(2000 + rng() % 20000));
    kill(child, SIGKILL);
    int status = 0;
    waitpid(child, &status, 0);
    const LabelLayer layer(seq);
    for (int f = 0; f < 3; ++f) {
      if (!layer.IsEdited(f)) continue;
      const cv::Mat m = layer.Effective(f);
      ASSERT_EQ(m.size(), cv::Size(32, 24)) << "round " << round << " frame " << f;
      EXPECT_EQ(cv::countNonZero(m), 64) << "round " << round << " frame " << f;
    }
    for (int f : layer.AutosavedFrames())
      EXPECT_EQ(cv::countNonZero(layer.Autosaved(f)), 64);
  }
}

TEST(LabelExport, RefusesASequenceWithoutLabels) {
  testing::TempDir tmp;
  const fs::path seq = MakeSequence(tmp / "seq");
  fs::remove_all(seq / "labels");
  EXPECT_THROW_WITH(ExportCoco(seq, tmp / "c.json"), InputError, "no labels");
}

}  // namespace
}  // namespace decant::dataset

namespace decant::dataset {
namespace {

TEST(LabelLayer, ScaleAnchorsAddToAndReplaceTheRecordedReadings) {
  testing::TempDir tmp;
  const fs::path seq = MakeSequence(tmp / "seq");
  LabelLayer layer(seq);
  EXPECT_TRUE(layer.ScaleAnchors().empty());
  const SequenceReader reader(seq);
  EXPECT_EQ(EffectiveScaleReadings(reader), (std::map<int, double>{{2, 42.0}}));
  layer.SaveScaleAnchors({{0, 0.0}, {2, 40.5}}, "test");
  EXPECT_EQ(layer.ScaleAnchors(), (std::map<int, double>{{0, 0.0}, {2, 40.5}}));
  EXPECT_EQ(EffectiveScaleReadings(reader), (std::map<int, double>{{0, 0.0}, {2, 40.5}}));
  // frames.csv is never touched.
  EXPECT_EQ(*SequenceReader(seq).record(2).scale_ml, 42.0);
  EXPECT_THROW_WITH(layer.SaveScaleAnchors({{1, -3.0}}, "bad"), InputError, "not a volume");
  EXPECT_THROW_WITH(layer.SaveScaleAnchors({{1, std::nan("")}}, "bad"), InputError, "not a volume");
  testing::WriteText(seq / "labels_edited" / "scale_anchors.csv", "index,scale_ml\n1,abc\n");
  EXPECT_THROW_WITH(layer.ScaleAnchors(), InputError, "row 2");
}

TEST(Catalog, ListsEverySequenceWithItsStatusAndTheUnreadableWithTheReason) {
  testing::TempDir tmp;
  MakeSequence(tmp / "mugs" / "a");
  const fs::path b = MakeSequence(tmp / "b");
  LabelLayer(b).Save(1, cv::Mat::zeros(24, 32, CV_8UC1), "test");
  fs::create_directories(b / "estimates");
  testing::WriteText(b / "estimates" / "model-based-thermal.csv", "frame,ml\n");
  testing::WriteText(b / "groundtruth.csv", "frame\n");
  fs::create_directories(tmp / "broken");
  testing::WriteText(tmp / "broken" / "meta.json", "{ not json");
  fs::create_directories(tmp / "not_a_sequence" / "rgb");

  const auto all = ScanDataset(tmp.path());
  ASSERT_EQ(all.size(), 3u);
  EXPECT_EQ(all[0].name, "b");
  EXPECT_EQ(all[1].name, "broken");
  EXPECT_EQ(all[2].name, "mugs/a");
  EXPECT_EQ(all[0].frames, 3);
  EXPECT_EQ(all[0].container_id, "tan_mug");
  ASSERT_TRUE(all[0].final_ml.has_value());
  EXPECT_DOUBLE_EQ(*all[0].final_ml, 42.0);  // the last scale reading
  EXPECT_EQ(all[0].thermal_labels, 3);
  EXPECT_EQ(all[0].edited_labels, 1);
  EXPECT_EQ(all[0].LabelStatus(), "thermal 3/3, 1 corrected");
  EXPECT_TRUE(all[0].ground_truth);
  EXPECT_EQ(all[0].estimates, std::vector<std::string>{"model-based-thermal"});
  EXPECT_TRUE(all[0].error.empty());
  EXPECT_FALSE(all[1].error.empty());  // listed, with why
  EXPECT_NE(all[1].error.find("meta.json"), std::string::npos) << all[1].error;
  EXPECT_FALSE(all[2].ground_truth);
  EXPECT_EQ(all[2].edited_labels, 0);
  EXPECT_EQ(ScanDataset(tmp / "mugs", 0).size(), 0u);  // a only one level down
  EXPECT_THROW_WITH(ScanDataset(tmp / "nothing"), InputError, "not a directory");
}

}  // namespace
}  // namespace decant::dataset
