// The colour detectors: shapes, state, save/load, training that learns, exact resume, the BLAS
// libtorch multiplies with, the region of interest and the precision-recall measures.
#include "decant/learning/detector_net.h"

#include <atomic>
#include <fstream>
#include <iterator>
#include <random>

#include <opencv2/imgproc.hpp>

#include "decant/base/error.h"
#include "decant/dataset/label_layer.h"
#include "decant/eval/detection.h"
#include "decant/eval/pipeline.h"
#include "decant/learning/detector_training.h"
#include "decant/learning/network_detector.h"
#include "decant/perception/liquid_detector.h"
#include "support/fixtures.h"
#include "support/test_support.h"

namespace decant::learning {
namespace {
namespace fs = std::filesystem;
using decant::testing::TempDir;

constexpr int kSize = 32;

// Frames of a "liquid" that is a dark blue disc moving over a noisy grey background; the label is
// the disc. Seeded.
DetectorSequence Blobs(std::uint64_t seed, int frames) {
  std::mt19937_64 rng(seed);
  DetectorSequence s;
  s.id = "blobs" + std::to_string(seed);
  double x = 8 + rng() % 16, y = 8 + rng() % 16;
  for (int i = 0; i < frames; ++i) {
    cv::Mat bgr(kSize, kSize, CV_8UC3);
    cv::randu(bgr, cv::Scalar(90, 90, 90), cv::Scalar(170, 170, 170));
    cv::Mat label(kSize, kSize, CV_8UC1, cv::Scalar(0));
    x = std::clamp(x + static_cast<double>(rng() % 5) - 2.0, 6.0, 26.0);
    y = std::clamp(y + static_cast<double>(rng() % 5) - 2.0, 6.0, 26.0);
    const int r = 4 + static_cast<int>(rng() % 3);
    cv::circle(bgr, {int(x), int(y)}, r, cv::Scalar(120, 50, 30), cv::FILLED);
    cv::circle(label, {int(x), int(y)}, r, cv::Scalar(255), cv::FILLED);
    s.bgr.push_back(bgr);
    s.label.push_back(label);
  }
  return s;
}

DetectorTrainOptions Tiny(DetectorArch arch) {
  DetectorTrainOptions o;
  o.net.arch = arch;
  o.net.input_size_px = kSize;
  o.net.window = 2;
  o.iterations = 6;
  o.batch = 2;
  o.unroll = 3;
  o.threads = 2;
  o.seed = 5;
  o.learning_rate = 1e-3;
  o.checkpoint_every_s = 3600;
  return o;
}

TEST(DetectorNet, EveryArchitectureMapsAFrameToProbabilitiesOfItsSize) {
  SetThreads(2);
  const DetectorSequence s = Blobs(1, 3);
  for (DetectorArch arch : {DetectorArch::kLstm, DetectorArch::kCnn, DetectorArch::kMultiFrame}) {
    DetectorConfig c;
    c.arch = arch;
    c.input_size_px = 64;
    DetectorNet net(c, 1);
    cv::Mat big;
    cv::resize(s.bgr[0], big, {100, 80});
    const cv::Mat p = net.Step(big);
    ASSERT_EQ(p.type(), CV_32FC1) << ToString(arch);
    EXPECT_EQ(p.rows, 64);
    EXPECT_EQ(p.cols, 64);
    double lo, hi;
    cv::minMaxLoc(p, &lo, &hi);
    EXPECT_GE(lo, 0.0);
    EXPECT_LE(hi, 1.0);
    EXPECT_GT(net.parameter_count(), 300000) << "the paper's tower has a 17x17 layer";
  }
}

TEST(DetectorNet, TheLstmCarriesStateAndResetForgetsIt) {
  DetectorConfig c;
  c.input_size_px = kSize;
  DetectorNet net(c, 3);
  const DetectorSequence s = Blobs(2, 2);
  const cv::Mat first = net.Step(s.bgr[0]).clone();
  const cv::Mat again = net.Step(s.bgr[0]).clone();
  EXPECT_GT(cv::norm(first, again, cv::NORM_INF), 1e-7) << "the second step saw the first's state";
  net.Reset();
  const cv::Mat reset = net.Step(s.bgr[0]);
  EXPECT_EQ(cv::norm(first, reset, cv::NORM_INF), 0.0);
}

TEST(DetectorNet, ArchitectureNamesRoundTripAndUnknownOnesAreRefused) {
  for (DetectorArch a : {DetectorArch::kLstm, DetectorArch::kCnn, DetectorArch::kMultiFrame})
    EXPECT_EQ(DetectorArchFromString(ToString(a)), a);
  EXPECT_THROW_WITH(DetectorArchFromString("resnet"), InputError, "resnet", "lstm, cnn or mf");
  DetectorConfig c;
  c.input_size_px = 100;
  EXPECT_THROW_WITH(c.Validate(), InputError, "input_size_px = 100", "multiple of 8");
}

TEST(DetectorNet, SavedAndLoadedGivesIdenticalOutputsAndRefusesTheWrongFile) {
  TempDir dir;
  DetectorConfig c;
  c.arch = DetectorArch::kMultiFrame;
  c.input_size_px = kSize;
  c.window = 3;
  DetectorNet net(c, 11);
  net.Save(dir.path(), {{"note", "test"}});
  DetectorNet loaded = DetectorNet::Load(dir.path());
  EXPECT_EQ(loaded.WeightsHash(), net.WeightsHash());
  EXPECT_EQ(loaded.config().window, 3);
  EXPECT_EQ(loaded.info().at("note"), "test");
  const DetectorSequence s = Blobs(3, 4);
  for (int i = 0; i < 4; ++i)
    EXPECT_EQ(cv::norm(net.Step(s.bgr[i]), loaded.Step(s.bgr[i]), cv::NORM_INF), 0.0) << i;

  EXPECT_THROW_WITH(DetectorNet::Load(dir.path(), DetectorArch::kLstm), InputError,
                    "a 'mf' detector", "expected 'lstm'");
  // Another format version is refused by name.
  nlohmann::json j;
  std::ifstream(dir / "model.json") >> j;
  j["format_version"] = 99;
  decant::testing::WriteText(dir / "model.json", j.dump());
  EXPECT_THROW_WITH(DetectorNet::Load(dir.path()), InputError, "format_version 99", "version 1");
  j["format_version"] = kModelFormatVersion;
  decant::testing::WriteText(dir / "model.json", j.dump());
  // Damaged weights (one bit flipped anywhere in a tensor, or the file cut short) are refused by
  // their CRC or their zip structure before libtorch reads them: its reader checks neither, and
  // crashed on a flipped bit (tests/data/fuzz/weights/).
  std::string bytes;
  {
    std::ifstream in(dir / "weights.pt", std::ios::binary);
    bytes.assign(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
  }
  const std::string whole = bytes;
  bytes[bytes.size() / 2] ^= 0x10;  // inside the largest tensor
  decant::testing::WriteText(dir / "weights.pt", bytes);
  EXPECT_THROW_WITH(DetectorNet::Load(dir.path()), InputError, "weights.pt",
                    "not a whole weights archive", "CRC-32");
  decant::testing::WriteText(dir / "weights.pt", whole.substr(0, whole.size() - 100));
  EXPECT_THROW_WITH(DetectorNet::Load(dir.path()), InputError, "weights.pt", "end record");
  decant::testing::WriteText(dir / "weights.pt", whole);
  EXPECT_EQ(DetectorNet::Load(dir.path()).WeightsHash(), net.WeightsHash());
  // Weights of another architecture do not fit.
  j["format_version"] = kModelFormatVersion;
  j["arch"] = "lstm";
  decant::testing::WriteText(dir / "model.json", j.dump());
  EXPECT_THROW_WITH(DetectorNet::Load(dir.path()), InputError, "weights.pt",
                    "do not fit a 'lstm' detector");
  decant::testing::WriteText(dir / "weights.pt", "not a torch archive");
  j["arch"] = "mf";
  decant::testing::WriteText(dir / "model.json", j.dump());
  EXPECT_THROW_WITH(DetectorNet::Load(dir.path()), InputError, "weights.pt");
  EXPECT_THROW_WITH(DetectorNet::Load(dir / "nothing"), InputError, "no model.json");
}

TEST(DetectorTraining, TheLossFallsAndTheNetworkFindsTheLiquid) {
  TempDir dir;
  const std::vector<DetectorSequence> data = {Blobs(10, 40), Blobs(11, 40)};
  DetectorTrainOptions o = Tiny(DetectorArch::kCnn);
  o.iterations = 150;
  o.learning_rate = 3e-3;
  o.liquid_weight = 3.0;
  DetectorNet net(o.net, o.seed);
  eval::PrecisionRecall before, after;
  const DetectorSequence test = Blobs(12, 10);
  for (int i = 0; i < 10; ++i)
    before.Add(net.Step(test.bgr[i]), test.label[i]);
  const DetectorTrainResult r = TrainDetector(net, data, o, dir.path(), false);
  ASSERT_EQ(r.iterations, 150);
  ASSERT_EQ(r.loss.size(), 150u);
  double first = 0, last = 0;
  for (int i = 0; i < 10; ++i)
    first += r.loss[i] / 10, last += r.loss[140 + i] / 10;
  EXPECT_LT(last, 0.7 * first) << "first " << first << ", last " << last;
  net.Reset();
  for (int i = 0; i < 10; ++i)
    after.Add(net.Step(test.bgr[i]), test.label[i]);
  ASSERT_TRUE(before.AveragePrecision() && after.AveragePrecision());
  EXPECT_GT(*after.AveragePrecision(), *before.AveragePrecision() + 0.2);
  EXPECT_GT(*after.AveragePrecision(), 0.7);
}

TEST(DetectorTraining, AResumedRunEndsWithTheWeightsOfAnUninterruptedOne) {
  for (DetectorArch arch : {DetectorArch::kLstm, DetectorArch::kMultiFrame}) {
    const std::vector<DetectorSequence> data = {Blobs(20, 12), Blobs(21, 9)};
    const DetectorTrainOptions o = Tiny(arch);
    TempDir straight_dir, resumed_dir;
    DetectorNet straight(o.net, o.seed);
    TrainDetector(straight, data, o, straight_dir.path(), false);

    // Interrupted after 2 iterations (as Ctrl-C does), then resumed in a new network.
    std::atomic<bool> cancel{false};
    DetectorNet first(o.net, o.seed);
    const DetectorTrainResult r1 = TrainDetector(
        first, data, o, resumed_dir.path(), false,
        [&](const DetectorTrainProgress& p) { cancel = p.iteration >= 2; }, &cancel);
    EXPECT_TRUE(r1.cancelled);
    EXPECT_EQ(r1.iterations, 2);
    DetectorNet second(o.net, 999);  // other initial weights: the checkpoint replaces them
    const DetectorTrainResult r2 = TrainDetector(second, data, o, resumed_dir.path(), true);
    EXPECT_TRUE(r2.resumed);
    EXPECT_EQ(r2.resumed_from, 2);
    EXPECT_EQ(r2.iterations, o.iterations);
    EXPECT_EQ(second.WeightsHash(), straight.WeightsHash()) << ToString(arch);

    // A resume with other options or other data is refused with the reason.
    DetectorTrainOptions other = o;
    other.batch = 3;
    EXPECT_THROW_WITH(TrainDetector(second, data, other, resumed_dir.path(), true), InputError,
                      "other options");
    EXPECT_THROW_WITH(TrainDetector(second, {Blobs(22, 12)}, o, resumed_dir.path(), true),
                      InputError, "other data");
  }
  TempDir empty;
  const DetectorTrainOptions o = Tiny(DetectorArch::kLstm);
  DetectorNet net(o.net, 1);
  EXPECT_THROW_WITH(TrainDetector(net, {Blobs(1, 5)}, o, empty.path(), true), InputError,
                    "nothing to resume");
}

TEST(DetectorTraining, BadDataIsRefused) {
  TempDir dir;
  const DetectorTrainOptions o = Tiny(DetectorArch::kCnn);
  DetectorNet net(o.net, 1);
  DetectorSequence no_liquid = Blobs(1, 4);
  for (cv::Mat& l : no_liquid.label)
    l.setTo(0);
  EXPECT_THROW_WITH(TrainDetector(net, {no_liquid}, o, dir.path(), false), InputError,
                    "no frame has a liquid label");
  DetectorSequence wrong = Blobs(1, 4);
  cv::resize(wrong.bgr[2], wrong.bgr[2], {40, 40});
  EXPECT_THROW_WITH(TrainDetector(net, {wrong}, o, dir.path(), false), InputError, "frame 2",
                    "32 px square");
  EXPECT_THROW_WITH(TrainDetector(net, {}, o, dir.path(), false), InputError, "no sequences");
}

TEST(Blas, LibtorchMultipliesWithAnOptimisedBlas) {
  SetThreads(2);
  const BlasReport r = CheckBlas();
  EXPECT_TRUE(r.optimised) << "libblas.so.3 is '" << r.library
                           << "': install libopenblas0-openmp (packaging/install-deps.sh)";
  // The reference BLAS takes about 1 s for this product here; OpenBLAS about 20 ms.
  EXPECT_LT(r.matmul_ms, 300.0) << r.library;
}

TEST(NetworkDetector, PutsTheNetworksOutputIntoTheRegionAndNothingElsewhere) {
  DetectorConfig c;
  c.arch = DetectorArch::kCnn;
  c.input_size_px = kSize;
  NetworkDetector d(DetectorNet(c, 4), cv::Rect(100, 50, 64, 64));
  sensors::Frame f;
  f.rgb = cv::Mat(240, 320, CV_8UC3, cv::Scalar(128, 128, 128));
  const cv::Mat p = d.Detect(f);
  ASSERT_EQ(p.size(), f.rgb.size());
  EXPECT_EQ(cv::countNonZero(p(cv::Rect(0, 0, 100, 240))), 0);
  EXPECT_GT(cv::countNonZero(p(cv::Rect(100, 50, 64, 64))), 0);
  EXPECT_EQ(d.channels(), 1u);
  f.rgb = cv::Mat(40, 40, CV_8UC3);
  EXPECT_THROW_WITH(d.Detect(f), InputError, "outside the image");
}

}  // namespace
}  // namespace decant::learning

namespace decant::perception {
namespace {

TEST(DetectionRoi, HoldsTheContainerAndTheStreamAboveItInsideTheImage) {
  using sensors::kRegionInner, sensors::kRegionNone, sensors::kRegionOuter;
  cv::Mat regions(480, 640, CV_8UC1, cv::Scalar(kRegionNone));
  regions(cv::Rect(300, 300, 80, 100)).setTo(kRegionOuter);
  regions(cv::Rect(310, 300, 60, 30)).setTo(kRegionInner);
  const cv::Rect roi = DetectionRoi(regions);
  EXPECT_EQ(roi.width, roi.height);
  EXPECT_EQ(roi & cv::Rect(300, 300, 80, 100), cv::Rect(300, 300, 80, 100));
  EXPECT_LE(roi.y, 300 - 40) << "0.4 box heights above the rim for the stream";
  EXPECT_EQ(roi & cv::Rect(0, 0, 640, 480), roi);
  // Near the edge it slides back in and keeps its size.
  cv::Mat edge(480, 640, CV_8UC1, cv::Scalar(0));
  edge(cv::Rect(600, 50, 40, 60)).setTo(kRegionInner);
  const cv::Rect e = DetectionRoi(edge);
  EXPECT_EQ(e & cv::Rect(0, 0, 640, 480), e);
  EXPECT_EQ(e.width, e.height);
  EXPECT_THROW_WITH(DetectionRoi(cv::Mat(480, 640, CV_8UC1, cv::Scalar(0))), InputError,
                    "no container");
  RoiOptions bad;
  bad.grow_up = -1;
  EXPECT_THROW_WITH(DetectionRoi(regions, bad), InputError, "grow_up");
}

}  // namespace
}  // namespace decant::perception

namespace decant::eval {
namespace {

namespace fs = std::filesystem;

// The crops are made once and cached beside the sequence; the cache is used while the sequence
// and its labels stay as they were, and made again when a label is corrected or the file is
// damaged.
TEST(DetectorCache, IsUsedUntilTheLabelsChangeAndReadsTheSameFrames) {
  decant::testing::TempDir dir;
  const fs::path seq = dir / "seq";
  decant::testing::RecordPour(seq, "tan_mug", 350, 0.5, 3);
  SequenceContext context(seq, decant::testing::BuiltinContainer("tan_mug"));
  context.WriteThermalLabels();
  bool cached = true;
  const learning::DetectorSequence made = LoadDetectorFrames(context, 48, {}, {}, &cached);
  EXPECT_FALSE(cached);
  ASSERT_TRUE(fs::exists(seq / "cache" / "detector-48px.bin"));
  ASSERT_EQ(made.bgr.size(), 15u);
  auto same = [](const learning::DetectorSequence& a, const learning::DetectorSequence& b) {
    if (a.bgr.size() != b.bgr.size()) return false;
    for (std::size_t i = 0; i < a.bgr.size(); ++i) {
      if (cv::norm(a.bgr[i], b.bgr[i], cv::NORM_INF) != 0.0 ||
          cv::norm(a.label[i], b.label[i], cv::NORM_INF) != 0.0)
        return false;
    }
    return true;
  };
  const learning::DetectorSequence again = LoadDetectorFrames(context, 48, {}, {}, &cached);
  EXPECT_TRUE(cached);
  EXPECT_TRUE(same(made, again));
  EXPECT_EQ(again.id, "seq");
  // Another size is another cache.
  LoadDetectorFrames(context, 32, {}, {}, &cached);
  EXPECT_FALSE(cached);
  // A corrected label: the cache is made again, with the correction.
  dataset::LabelLayer(seq).Save(4, cv::Mat(480, 640, CV_8UC1, cv::Scalar(255)), "all liquid");
  const learning::DetectorSequence corrected = LoadDetectorFrames(context, 48, {}, {}, &cached);
  EXPECT_FALSE(cached);
  EXPECT_EQ(cv::countNonZero(corrected.label[4]), 48 * 48);
  EXPECT_EQ(cv::norm(corrected.label[3], made.label[3], cv::NORM_INF), 0.0);
  LoadDetectorFrames(context, 48, {}, {}, &cached);
  EXPECT_TRUE(cached);
  // A damaged cache is not trusted.
  fs::resize_file(seq / "cache" / "detector-48px.bin", 1000);
  EXPECT_TRUE(same(corrected, LoadDetectorFrames(context, 48, {}, {}, &cached)));
  EXPECT_FALSE(cached);
}

TEST(PrecisionRecall, AveragePrecisionMatchesAHandComputedCurve) {
  // Scores 0.9 (liquid), 0.8 (not), 0.7 (liquid), 0.1 (not): precision 1 at recall 0.5, then
  // 2/3 at recall 1, so AP = 0.5 * 1 + 0.5 * 2/3.
  cv::Mat score = (cv::Mat_<float>(1, 4) << 0.9f, 0.8f, 0.7f, 0.1f);
  cv::Mat truth = (cv::Mat_<unsigned char>(1, 4) << 255, 0, 255, 0);
  PrecisionRecall pr;
  pr.Add(score, truth);
  ASSERT_TRUE(pr.AveragePrecision());
  EXPECT_NEAR(*pr.AveragePrecision(), 0.5 + 0.5 * 2.0 / 3.0, 1e-12);
  EXPECT_NEAR(pr.IoU(0.5), 2.0 / 3.0, 1e-12);  // {0.9, 0.8, 0.7} against {0.9, 0.7}
  EXPECT_EQ(pr.positives(), 2);
  const auto curve = pr.Curve();
  ASSERT_EQ(curve.size(), 4u);
  EXPECT_DOUBLE_EQ(curve.back().recall, 1.0);
  EXPECT_DOUBLE_EQ(curve.back().precision, 0.5);
  // Only the masked pixels count.
  PrecisionRecall masked;
  masked.Add(score, truth, (cv::Mat_<unsigned char>(1, 4) << 255, 0, 255, 255));
  EXPECT_NEAR(*masked.AveragePrecision(), 1.0, 1e-12);
  EXPECT_FALSE(PrecisionRecall().AveragePrecision());
  EXPECT_THROW_WITH(pr.Add(score, cv::Mat(2, 2, CV_8UC1)), InputError, "same size");
}

}  // namespace
}  // namespace decant::eval
