#include "decant/dataset/sequence.h"
#include "decant/sensors/image_file.h"

#include <fstream>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include "decant/base/error.h"
#include "decant/dataset/async_writer.h"
#include "small_sequence.h"
#include "support/test_support.h"

namespace decant::dataset {
namespace {

using testing::TempDir;
using testing_small::SmallFrame;
using testing_small::SmallMeta;

TEST(Sequence, RoundTripIsLossless) {
  TempDir dir;
  {
    SequenceWriter w(dir / "seq", SmallMeta());
    for (int i = 0; i < 5; ++i)
      w.Append(SmallFrame(i));
  }
  const SequenceReader r(dir / "seq");
  EXPECT_EQ(r.frame_count(), 5);
  EXPECT_TRUE(r.has_truth());
  EXPECT_EQ(r.meta().container_id, "tan_mug");
  EXPECT_EQ(r.meta().seed.value(), 7u);
  EXPECT_NEAR(r.duration_s(), 5 / 30.0, 1e-12);
  EXPECT_EQ(r.FrameAtTime(0.0), 0);
  EXPECT_EQ(r.FrameAtTime(2.5 / 30.0), 3);  // the first frame at or after the time
  EXPECT_EQ(r.FrameAtTime(100.0), r.frame_count() - 1);
  for (int i : {3, 0, 4}) {  // random access
    const sensors::Frame expected = SmallFrame(i);
    const sensors::Frame got = r.ReadFrame(i);
    EXPECT_EQ(cv::norm(got.rgb, expected.rgb, cv::NORM_INF), 0.0);
    EXPECT_EQ(cv::norm(got.depth_mm, expected.depth_mm, cv::NORM_INF), 0.0);
    EXPECT_EQ(cv::norm(got.thermal, expected.thermal, cv::NORM_INF), 0.0);
    EXPECT_EQ(cv::norm(got.truth_mask, expected.truth_mask, cv::NORM_INF), 0.0);
    EXPECT_DOUBLE_EQ(got.time_s, expected.time_s);
    EXPECT_DOUBLE_EQ(got.wrist_angle_rad, expected.wrist_angle_rad);
    EXPECT_EQ(got.scale_ml.has_value(), expected.scale_ml.has_value());
    ASSERT_TRUE(got.truth.has_value());
    EXPECT_DOUBLE_EQ(got.truth->target_ml, expected.truth->target_ml);
  }
  EXPECT_TRUE(CheckSequence(dir / "seq").ok());
}

// A colour-only rig (`--no-thermal`): meta.json names no thermal camera, there is no thermal
// folder, frames read with no thermal image, and a frame that brings one is refused by name.
TEST(Sequence, ARigWithNoThermalCameraRecordsAndReadsWithoutOne) {
  TempDir dir;
  SequenceMeta meta = SmallMeta();
  meta.has_thermal = false;
  meta.thermal_scale.kelvin_per_count = 0.0;  // unused, so not checked
  {
    SequenceWriter w(dir / "seq", meta);
    for (int i = 0; i < 3; ++i) {
      sensors::Frame f = SmallFrame(i);
      f.thermal.release();
      w.Append(f);
    }
    EXPECT_THROW_WITH(w.Append(SmallFrame(3)), InputError, "frame 3", "a thermal image",
                      "no thermal camera");
  }
  std::ifstream in(dir / "seq" / "meta.json");
  const nlohmann::json j = nlohmann::json::parse(in);
  EXPECT_FALSE(j["cameras"].contains("thermal")) << j["cameras"].dump();
  EXPECT_TRUE(j["cameras"].contains("rgb"));
  EXPECT_FALSE(std::filesystem::exists(dir / "seq" / "thermal"));
  const SequenceReader r(dir / "seq");
  EXPECT_FALSE(r.meta().has_thermal);
  EXPECT_EQ(r.frame_count(), 3);
  const sensors::Frame got = r.ReadFrame(2);
  EXPECT_TRUE(got.thermal.empty());
  EXPECT_EQ(cv::norm(got.rgb, SmallFrame(2).rgb, cv::NORM_INF), 0.0);
  EXPECT_TRUE(CheckSequence(dir / "seq").ok());
  // A sequence with a thermal camera still refuses a frame without its thermal image.
  SequenceWriter w(dir / "with", SmallMeta());
  sensors::Frame f = SmallFrame(0);
  f.thermal.release();
  EXPECT_THROW_WITH(w.Append(f), InputError, "no thermal image");
}

// A sequence stored noise-free with its noise named reads with the noise added: what
// SensorNoiseModel::Apply gives on the frame, and never the stored bytes.
TEST(Sequence, NoiseNamedInMetaIsAddedOnRead) {
  TempDir dir;
  SequenceMeta meta = SmallMeta();
  const sensors::SensorNoise noise{
      .seed = 99, .rgb_sigma_levels = 2.0, .depth_scale = 1.0, .thermal_sigma_counts = 25.0};
  meta.sensor_noise = noise;
  {
    SequenceWriter w(dir / "seq", meta);
    for (int i = 0; i < 3; ++i)
      w.Append(SmallFrame(i));
  }
  const SequenceReader r(dir / "seq");
  ASSERT_TRUE(r.meta().sensor_noise.has_value());
  EXPECT_EQ(*r.meta().sensor_noise, noise);
  const sensors::SensorNoiseModel model(noise);
  for (int i = 0; i < 3; ++i) {
    sensors::Frame expected = SmallFrame(i);
    const cv::Mat stored_rgb = expected.rgb.clone();
    model.Apply(i, &expected.rgb, &expected.depth_mm, &expected.thermal);
    const sensors::Frame got = r.ReadFrame(i);
    EXPECT_EQ(cv::norm(got.rgb, expected.rgb, cv::NORM_INF), 0.0);
    EXPECT_EQ(cv::norm(got.depth_mm, expected.depth_mm, cv::NORM_INF), 0.0);
    EXPECT_EQ(cv::norm(got.thermal, expected.thermal, cv::NORM_INF), 0.0);
    EXPECT_GT(cv::norm(got.rgb, stored_rgb, cv::NORM_L1), 0.0);
    EXPECT_EQ(cv::norm(got.truth_mask, SmallFrame(i).truth_mask, cv::NORM_INF), 0.0);
  }
}

// A frame as a simulated camera delivers it: frame `noise_frame` of `noise` on SmallFrame(i)'s
// images, with those images as its noise-free ones.
sensors::Frame NoisyFrame(int i, const sensors::SensorNoise& noise, int noise_frame) {
  sensors::Frame f = SmallFrame(i);
  auto clean = std::make_shared<sensors::NoiseFreeImages>();
  clean->rgb = f.rgb.clone();
  clean->depth_mm = f.depth_mm.clone();
  clean->thermal = f.thermal.clone();
  clean->noise = noise;
  clean->noise_frame = noise_frame;
  sensors::SensorNoiseModel(noise).Apply(noise_frame, &f.rgb, &f.depth_mm, &f.thermal);
  f.noise_free = std::move(clean);
  return f;
}

// A pour's recording of the simulator (the writer deciding the runs): each frame whose noise-free
// images carry the meta's noise is stored noise-free, whatever the noise's frame, and every frame
// reads back as the camera delivered it; meta.json says, run by run, which noise each has, and
// says it before the frame is on disk.
TEST(Sequence, AWriterStoresSimulatedFramesNoiseFreeRunByRunAndReadsBackWhatTheCameraSaw) {
  TempDir dir;
  SequenceMeta meta = SmallMeta();
  const sensors::SensorNoise noise{
      .seed = 41, .rgb_sigma_levels = 3.0, .depth_scale = 1.0, .thermal_sigma_counts = 30.0};
  meta.sensor_noise = noise;
  meta.sensor_noise_runs = std::vector<NoiseRun>{{0, 5}};  // the caller's, not the writer's
  sensors::SensorNoise other = noise;
  other.seed = 42;
  // Recorded frame: 0 and 1 the world's 137 and 138; 2 after a skipped world frame (140); 3 from
  // a camera that names no noise-free images; 4 of another noise; 5 and 6 the world's 141, 142;
  // 7 below.
  std::vector<sensors::Frame> given;
  given.push_back(NoisyFrame(0, noise, 137));
  given.push_back(NoisyFrame(1, noise, 138));
  given.push_back(NoisyFrame(2, noise, 140));
  given.push_back(NoisyFrame(3, noise, 139));
  given.back().noise_free.reset();
  given.push_back(NoisyFrame(4, other, 140));
  given.push_back(NoisyFrame(5, noise, 141));
  given.push_back(NoisyFrame(6, noise, 142));
  // 7: drawn on after capture, its noise-free images riding along: stored as drawn.
  given.push_back(NoisyFrame(7, noise, 143));
  given.back().rgb.at<cv::Vec3b>(5, 6) = cv::Vec3b(1, 2, 3);
  given.back().rgb.at<cv::Vec3b>(5, 7) = cv::Vec3b(200, 201, 202);
  std::vector<nlohmann::json> runs_on_disk;
  {
    SequenceWriter w(dir / "seq", meta);
    for (const sensors::Frame& f : given) {
      const SequenceWriter::EncodedFrame encoded = w.Encode(f);
      w.Commit(encoded);
      std::ifstream in(dir / "seq" / "meta.json");
      runs_on_disk.push_back(nlohmann::json::parse(in)["sensor_noise_runs"]);
    }
    SequenceMeta outcome = meta;
    outcome.sensor_noise_runs.reset();  // an update of the meta keeps the writer's runs
    outcome.sensor_noise = other;       // and the noise they name
    outcome.producer["outcome"] = "done";
    w.UpdateMeta(outcome);
  }
  const SequenceReader r(dir / "seq");
  const std::vector<NoiseRun> expected_runs{
      {0, 137}, {2, 140}, {3, std::nullopt}, {5, 141}, {7, std::nullopt}};
  ASSERT_TRUE(r.meta().sensor_noise_runs.has_value());
  EXPECT_EQ(*r.meta().sensor_noise_runs, expected_runs);
  EXPECT_EQ(r.meta().producer["outcome"], "done");
  EXPECT_EQ(*r.meta().sensor_noise, noise);
  EXPECT_EQ(r.meta().format_version, 3);
  EXPECT_EQ(runs_on_disk[1], nlohmann::json::parse("[[0, 137]]"));
  EXPECT_EQ(runs_on_disk[3], nlohmann::json::parse("[[0, 137], [2, 140], [3, null]]"));
  EXPECT_EQ(r.meta().NoiseFrameOf(1), 138);
  EXPECT_EQ(r.meta().NoiseFrameOf(3), std::nullopt);
  EXPECT_EQ(r.meta().NoiseFrameOf(4), std::nullopt);
  EXPECT_EQ(r.meta().NoiseFrameOf(6), 142);
  for (int i = 0; i < static_cast<int>(given.size()); ++i) {
    const sensors::Frame got = r.ReadFrame(i);
    EXPECT_EQ(cv::norm(got.rgb, given[i].rgb, cv::NORM_INF), 0.0) << i;
    EXPECT_EQ(cv::norm(got.depth_mm, given[i].depth_mm, cv::NORM_INF), 0.0) << i;
    EXPECT_EQ(cv::norm(got.thermal, given[i].thermal, cv::NORM_INF), 0.0) << i;
    // On disk: the noise-free images where a run has noise, the camera's own elsewhere.
    const cv::Mat stored = sensors::ReadImage(r.ImagePath("rgb", i), cv::IMREAD_UNCHANGED, "rgb");
    const cv::Mat& expected_stored = r.meta().NoiseFrameOf(i) ? SmallFrame(i).rgb : given[i].rgb;
    EXPECT_EQ(cv::norm(stored, expected_stored, cv::NORM_INF), 0.0) << i;
  }
  EXPECT_TRUE(CheckSequence(dir / "seq").ok());

  // Refused on read: runs in a format 2 meta, runs without the noise, a first run after frame 0,
  // runs out of order, a run that is not a pair of frame numbers.
  auto meta_json = [&] {
    std::ifstream in(dir / "seq" / "meta.json");
    return nlohmann::json::parse(in);
  };
  const nlohmann::json good = meta_json();
  auto refused = [&](nlohmann::json j, const std::string& why) {
    testing::WriteText(dir / "seq" / "meta.json", j.dump(2));
    EXPECT_THROW_WITH(SequenceReader(dir / "seq"), InputError, "sensor_noise_runs", why.c_str());
  };
  nlohmann::json j = good;
  j["format_version"] = 2;
  refused(j, "format_version 3");
  j = good;
  j.erase("sensor_noise");
  refused(j, "needs sensor_noise");
  j = good;
  j["sensor_noise_runs"] = nlohmann::json::parse("[[1, 137]]");
  refused(j, "frame 0");
  j = good;
  j["sensor_noise_runs"] = nlohmann::json::parse("[[0, 137], [3, 9], [3, 10]]");
  refused(j, "not after the run before");
  for (const char* bad :
       {"[[0]]", "[[0, -1]]", "[[0, 1.5]]", "[[-1, 0]]", "{\"0\": 1}", "[[0, 3000000000]]"}) {
    j = good;
    j["sensor_noise_runs"] = nlohmann::json::parse(bad);
    refused(j, "");
  }
  // A noise frame past the last an int holds is refused when the frame is read, by name.
  j = good;
  j["sensor_noise_runs"] = nlohmann::json::parse("[[0, 2147483647]]");
  testing::WriteText(dir / "seq" / "meta.json", j.dump(2));
  const SequenceReader far(dir / "seq");
  EXPECT_NO_THROW(far.ReadFrame(0));
  EXPECT_THROW_WITH(far.ReadFrame(1), InputError, "sensor_noise_runs", "past the last");
}

TEST(SensorNoise, HasTheNamedSpreadAndDependsOnSeedAndFrame) {
  sensors::SensorNoise noise;
  noise.seed = 5;
  noise.rgb_sigma_levels = 3.0;
  noise.depth_scale = 1.0;
  noise.thermal_sigma_counts = 20.0;
  const sensors::SensorNoiseModel model(noise);
  cv::Mat rgb(240, 320, CV_8UC3, cv::Scalar(128, 128, 128));
  cv::Mat depth(240, 320, CV_16UC1, cv::Scalar(1000));  // 1 m: sigma 1.2 + 1.9 * 0.36 = 1.884 mm
  cv::Mat thermal(240, 320, CV_16UC1, cv::Scalar(30000));
  depth(cv::Rect(0, 0, 10, 10)).setTo(0);  // no return stays no return
  cv::Mat rgb0 = rgb.clone(), depth0 = depth.clone(), thermal0 = thermal.clone();
  model.Apply(4, &rgb, &depth, &thermal);
  cv::Scalar mean, sd;
  cv::meanStdDev(rgb.reshape(1), mean, sd);
  EXPECT_NEAR(mean[0], 128.0, 0.05);
  EXPECT_NEAR(sd[0], 3.0, 0.1);  // rounding adds 1/12 to the variance: sqrt(9.083) = 3.01
  cv::Mat depth_f;
  depth(cv::Rect(10, 10, 310, 230)).convertTo(depth_f, CV_64F);
  cv::meanStdDev(depth_f, mean, sd);
  EXPECT_NEAR(mean[0], 1000.0, 0.05);
  EXPECT_NEAR(sd[0], 1.884, 0.08);
  EXPECT_EQ(cv::countNonZero(depth(cv::Rect(0, 0, 10, 10))), 0);
  cv::Mat thermal_f;
  thermal.convertTo(thermal_f, CV_64F);
  cv::meanStdDev(thermal_f, mean, sd);
  EXPECT_NEAR(sd[0], 20.0, 0.3);
  // The same seed and frame give the same noise; another frame or seed, other noise.
  cv::Mat again = rgb0.clone(), other_frame = rgb0.clone(), other_seed = rgb0.clone();
  model.Apply(4, &again, nullptr, nullptr);
  model.Apply(5, &other_frame, nullptr, nullptr);
  sensors::SensorNoise reseeded = noise;
  reseeded.seed = 6;
  sensors::SensorNoiseModel(reseeded).Apply(4, &other_seed, nullptr, nullptr);
  EXPECT_EQ(cv::norm(again, rgb, cv::NORM_INF), 0.0);
  EXPECT_GT(cv::norm(other_frame, rgb, cv::NORM_L1), 0.0);
  EXPECT_GT(cv::norm(other_seed, rgb, cv::NORM_L1), 0.0);
  // Saturation at the ends of the range, never wrap-around.
  cv::Mat white(64, 64, CV_8UC3, cv::Scalar(255, 255, 255));
  model.Apply(1, &white, nullptr, nullptr);
  double lo = 0.0, hi = 0.0;
  cv::minMaxLoc(white.reshape(1), &lo, &hi);
  EXPECT_EQ(hi, 255.0);
  EXPECT_GT(lo, 230.0);
}

TEST(Sequence, ReadsFormatOneRefusesNewerAndNoiseInFormatOne) {
  TempDir dir;
  {
    SequenceWriter w(dir / "seq", SmallMeta());
    w.Append(SmallFrame(0));
  }
  auto meta_json = [&] {
    std::ifstream in(dir / "seq" / "meta.json");
    return nlohmann::json::parse(in);
  };
  auto rewrite = [&](const nlohmann::json& j) {
    testing::WriteText(dir / "seq" / "meta.json", j.dump(2));
  };
  nlohmann::json j = meta_json();
  EXPECT_EQ(j["format_version"], 2);  // the lowest that holds it: no sensor_noise_runs
  j["format_version"] = 1;            // what Decant wrote before noise-free storage
  rewrite(j);
  EXPECT_EQ(SequenceReader(dir / "seq").meta().format_version, 1);
  EXPECT_EQ(cv::norm(SequenceReader(dir / "seq").ReadFrame(0).rgb, SmallFrame(0).rgb, cv::NORM_INF),
            0.0);
  j["sensor_noise"] = {{"model_version", 1},
                       {"seed", 1},
                       {"rgb_sigma_levels", 1.0},
                       {"depth_scale", 1.0},
                       {"thermal_sigma_counts", 10.0}};
  rewrite(j);
  EXPECT_THROW_WITH(SequenceReader(dir / "seq"), InputError, "sensor_noise", "format_version 1");
  j.erase("sensor_noise");
  j["format_version"] = kFormatVersion + 1;
  rewrite(j);
  static_assert(kFormatVersion == 3);
  EXPECT_THROW_WITH(SequenceReader(dir / "seq"), InputError, "format_version",
                    "the sequence has 4");
  j["format_version"] = kFormatVersion;
  j["sensor_noise"] = {{"model_version", 2},
                       {"seed", 1},
                       {"rgb_sigma_levels", 1.0},
                       {"depth_scale", 1.0},
                       {"thermal_sigma_counts", 10.0}};
  rewrite(j);
  EXPECT_THROW_WITH(SequenceReader(dir / "seq"), InputError, "model_version", "the sequence has 2");
}

TEST(Sequence, KilledWriterLeavesAReadablePrefix) {
  TempDir dir;
  {
    SequenceWriter w(dir / "seq", SmallMeta());
    for (int i = 0; i < 3; ++i)
      w.Append(SmallFrame(i));
  }
  // What a kill mid-frame leaves: a half-written image under its temporary name and a row cut
  // short.
  testing::WriteText(dir / "seq" / "rgb" / "000003.png.partial", "\x89PNG half");
  std::ofstream(dir / "seq" / "frames.csv", std::ios::app) << "3,0.1,0.0";
  const SequenceReader r(dir / "seq");
  EXPECT_EQ(r.frame_count(), 3);
  EXPECT_TRUE(CheckSequence(dir / "seq").ok());
}

TEST(Sequence, RefusesToOverwriteUnlessAsked) {
  TempDir dir;
  { SequenceWriter w(dir / "seq", SmallMeta()); }
  EXPECT_THROW_WITH(SequenceWriter(dir / "seq", SmallMeta()), InputError, "already exists");
  WriterOptions o;
  o.overwrite = true;
  EXPECT_NO_THROW(SequenceWriter(dir / "seq", SmallMeta(), o));
}

TEST(Sequence, WriterRefusesWrongSizesAndOrder) {
  TempDir dir;
  SequenceWriter w(dir / "seq", SmallMeta());
  EXPECT_THROW_WITH(w.Append(SmallFrame(1)), InputError, "index 1", "expected 0");
  sensors::Frame f = SmallFrame(0);
  f.thermal = cv::Mat(24, 32, CV_16UC1, cv::Scalar(0));
  EXPECT_THROW_WITH(w.Append(f), InputError, "thermal image is 32x24");
  EXPECT_EQ(w.frames_written(), 0);
}

// Two encoders write the same files as one: frames are encoded side by side and put in place in
// the order they came. A frame that cannot be written ends the writing there: the frames before
// it are whole, none after it is written, and its error (not a later frame's) comes back.
TEST(Sequence, TwoEncodersWriteTheSameFilesAndStopAtTheFirstBadFrame) {
  TempDir dir;
  auto record = [&](const std::string& name, int encoders, int bad_frame) {
    SequenceWriter w(dir / name, SmallMeta());
    AsyncSequenceWriter async(&w, 4, encoders);
    int afters = 0;
    for (int i = 0; i < 12; ++i) {
      sensors::Frame f = SmallFrame(i, /*truth=*/i % 3 != 0);
      if (i == bad_frame) f.depth_mm = cv::Mat(3, 3, CV_16UC1, cv::Scalar(0));
      if (i > 2 && i % 4 == 0) f.truth_mask.at<uchar>(1, 1) = 128;  // not 0/255: stored 8-bit
      try {
        async.Push(std::move(f), [&afters, i] { afters = i + 1; });
      } catch (const InputError&) {
        break;  // Push reports an earlier frame's error
      }
    }
    std::string error;
    try {
      async.Finish();
    } catch (const InputError& e) {
      error = e.what();
    }
    EXPECT_EQ(afters, w.frames_written());  // every written frame ran its `after`, in order
    return error;
  };
  EXPECT_EQ(record("one", 1, -1), "");
  EXPECT_EQ(record("two", 2, -1), "");
  for (const char* channel : {"rgb", "depth", "thermal", "truth"}) {
    for (const auto& e : std::filesystem::directory_iterator(dir / "one" / channel)) {
      const auto other = dir / "two" / channel / e.path().filename();
      ASSERT_TRUE(std::filesystem::exists(other)) << other;
      EXPECT_EQ(testing::ReadBytes(e.path()), testing::ReadBytes(other)) << other;
    }
  }
  EXPECT_EQ(testing::ReadBytes(dir / "one" / "frames.csv"),
            testing::ReadBytes(dir / "two" / "frames.csv"));
  const SequenceReader two(dir / "two");
  ASSERT_EQ(two.frame_count(), 12);
  for (int i : {1, 8}) {  // a 0/255 mask (one bit a pixel) and one with a 128 (8-bit)
    sensors::Frame expected = SmallFrame(i);
    if (i == 8) expected.truth_mask.at<uchar>(1, 1) = 128;
    EXPECT_EQ(cv::norm(two.ReadFrame(i).truth_mask, expected.truth_mask, cv::NORM_INF), 0.0) << i;
  }

  const std::string error = record("bad", 2, 5);
  EXPECT_NE(error.find("frame 5: depth image is 3x3"), std::string::npos) << error;
  const SequenceReader bad(dir / "bad");
  EXPECT_EQ(bad.frame_count(), 5);
  EXPECT_FALSE(std::filesystem::exists(dir / "bad" / "rgb" / "000006.png"));
}

class Malformed : public ::testing::Test {
 protected:
  void SetUp() override {
    SequenceWriter w(dir_ / "seq", SmallMeta());
    for (int i = 0; i < 3; ++i)
      w.Append(SmallFrame(i));
  }
  std::filesystem::path seq() const { return dir_ / "seq"; }
  TempDir dir_;
};

TEST_F(Malformed, MissingMeta) {
  std::filesystem::remove(seq() / "meta.json");
  EXPECT_THROW_WITH(SequenceReader{seq()}, InputError, "missing meta.json");
  EXPECT_FALSE(CheckSequence(seq()).ok());
}

TEST_F(Malformed, MetaWithWrongField) {
  testing::WriteText(seq() / "meta.json", R"({"format_version": 1, "source": "moon"})");
  EXPECT_THROW_WITH(SequenceReader{seq()}, InputError, "meta.json", "source");
}

TEST_F(Malformed, CorruptPng) {
  testing::WriteText(seq() / "thermal" / "000001.png", "\x89PNG\r\n\x1a\n garbage");
  const SequenceReader r(seq());
  EXPECT_THROW_WITH(r.ReadFrame(1), InputError, "thermal/000001.png", "corrupt");
  const CheckReport report = CheckSequence(seq());
  ASSERT_EQ(report.problems.size(), 1u);
  EXPECT_NE(report.problems[0].find("000001.png"), std::string::npos);
}

TEST_F(Malformed, RowsOutOfOrder) {
  std::ifstream in(seq() / "frames.csv");
  std::string header, a, b, c;
  std::getline(in, header);
  std::getline(in, a);
  std::getline(in, b);
  std::getline(in, c);
  testing::WriteText(seq() / "frames.csv", header + "\n" + a + "\n" + c + "\n" + b + "\n");
  EXPECT_THROW_WITH(SequenceReader{seq()}, InputError, "frames.csv", "out of order");
}

TEST_F(Malformed, WrongImageSize) {
  cv::Mat small(10, 10, CV_8UC3, cv::Scalar(1, 2, 3));
  std::vector<uchar> png;
  ASSERT_TRUE(sensors::EncodeImage(".png", small, png));
  WriteFileAtomically(seq() / "rgb" / "000002.png", std::string(png.begin(), png.end()));
  EXPECT_THROW_WITH(SequenceReader(seq()).ReadFrame(2), InputError, "rgb/000002.png", "10x10",
                    "expected 32x24");
}

TEST_F(Malformed, MissingImage) {
  std::filesystem::remove(seq() / "depth" / "000000.png");
  EXPECT_THROW_WITH(SequenceReader(seq()).ReadFrame(0), InputError, "depth/000000.png", "missing");
}

TEST_F(Malformed, BadNumberInCsv) {
  std::ofstream(seq() / "frames.csv", std::ios::app) << "3,zero,0,0,,,,,\n";
  EXPECT_THROW_WITH(SequenceReader{seq()}, InputError, "time_s", "'zero'");
}

TEST(MeshHash, StableAndSensitive) {
  std::vector<Eigen::Vector3d> v{{0, 0, 0}, {1, 0, 0}, {0, 1, 0}};
  std::vector<Eigen::Vector3i> t{{0, 1, 2}};
  const std::string h = MeshHash(v, t);
  EXPECT_EQ(h, MeshHash(v, t));
  EXPECT_EQ(h.rfind("fnv1a64:", 0), 0u);
  v[1].x() = 1.001;
  EXPECT_NE(h, MeshHash(v, t));
}

}  // namespace
}  // namespace decant::dataset
