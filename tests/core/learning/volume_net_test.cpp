// The model-free volume networks: shapes and names, saving, the multi-frame window and the LSTM
// state, training on a synthetic "container" whose detection height tells the volume, exact
// resume, and the inputs cropped from whole images.
#include "decant/learning/volume_net.h"

#include <atomic>
#include <cmath>
#include <random>

#include <opencv2/imgproc.hpp>

#include "decant/base/error.h"
#include "decant/base/json_file.h"
#include "decant/learning/network_detector.h"
#include "decant/learning/volume_training.h"
#include "support/test_support.h"

namespace decant::learning {
namespace {
using decant::testing::TempDir;
namespace fs = std::filesystem;

constexpr int kSize = 32;

// A sequence of detections of a box-shaped container filling from `v0` to `v1` ml over the
// frames (the heatmap is the liquid's column, 0.9 inside, noisy elsewhere), 0-400 ml over the
// box's 24 px. Seeded.
VolumeSequence Filling(std::uint64_t seed, int frames, double v0, double v1, int channels = 1) {
  std::mt19937_64 rng(seed);
  VolumeSequence s;
  s.id = "filling" + std::to_string(seed);
  for (int i = 0; i < frames; ++i) {
    const double v = v0 + (v1 - v0) * i / std::max(1, frames - 1);
    cv::Mat det(kSize, kSize, CV_8UC1);
    cv::randu(det, 0, 40);
    const int top = 28 - static_cast<int>(std::lround(24.0 * v / 400.0));
    if (top < 28) det(cv::Rect(8, top, 16, 28 - top)).setTo(230);
    cv::Mat input = det;
    if (channels > 1) {
      std::vector<cv::Mat> planes(channels, det);
      for (int c = 1; c < channels; ++c)
        planes[c] = cv::Mat(kSize, kSize, CV_8UC1, cv::Scalar(static_cast<double>(rng() % 255)));
      cv::merge(planes, input);
    }
    s.input.push_back(input);
    s.volume_ml.push_back(v);
  }
  return s;
}

VolumeTrainOptions Tiny(VolumeArch arch) {
  VolumeTrainOptions o;
  o.net.arch = arch;
  o.net.input_size_px = kSize;
  o.net.window = 3;
  o.net.window_stride = 2;
  o.net.classes = 20;
  o.iterations = 6;
  o.batch = 4;
  o.unroll = 4;
  o.threads = 2;
  o.seed = 3;
  o.learning_rate = 1e-3;
  o.checkpoint_every_s = 3600;
  return o;
}

TEST(VolumeNet, EveryVariantHasItsNameAndGivesADistributionOverTheClasses) {
  for (VolumeArch arch : {VolumeArch::kCnn, VolumeArch::kMultiFrame, VolumeArch::kLstm})
    for (VolumeInputs inputs :
         {VolumeInputs::kDetection, VolumeInputs::kDetectionRgb, VolumeInputs::kDetectionDepth}) {
      VolumeTrainOptions o = Tiny(arch);
      o.net.inputs = inputs;
      VolumeNet net(o.net, 1);
      EXPECT_EQ(net.config().Name(), std::string(ToString(arch)) + "-" + ToString(inputs));
      const VolumeSequence s = Filling(1, 1, 100, 100, Channels(inputs));
      const std::vector<double> p = net.Step(s.input[0]);
      ASSERT_EQ(p.size(), 20u);
      double sum = 0.0;
      for (double v : p) {
        EXPECT_GE(v, 0.0);
        sum += v;
      }
      EXPECT_NEAR(sum, 1.0, 1e-9);
      // The wrong number of channels is refused by name.
      const cv::Mat wrong(kSize, kSize, CV_8UC(Channels(inputs) == 1 ? 2 : 1), cv::Scalar(0));
      EXPECT_THROW_WITH(net.Step(wrong), InputError, net.config().Name().c_str(), "channels");
    }
  EXPECT_EQ(VolumeInputsFromString("det+rgb"), VolumeInputs::kDetectionRgb);
  EXPECT_THROW_WITH(VolumeArchFromString("rnn"), InputError, "'rnn'", "cnn, mf or lstm");
  VolumeNetConfig c;
  c.input_size_px = 100;
  EXPECT_THROW_WITH(c.Validate(), InputError, "input_size_px = 100");
  EXPECT_EQ(c.ClassOf(-5.0), 0);
  EXPECT_EQ(c.ClassOf(399.9), 99);
  EXPECT_EQ(c.ClassOf(1e9), 99);
  EXPECT_EQ(c.ClassOf(6.0), 1);
}

TEST(VolumeNet, TheWindowAndTheLstmStateCarryFromFrameToFrameAndResetForgetsThem) {
  const VolumeSequence s = Filling(2, 8, 0, 350);
  for (VolumeArch arch : {VolumeArch::kMultiFrame, VolumeArch::kLstm}) {
    VolumeNet net(Tiny(arch).net, 4);
    std::vector<std::vector<double>> first;
    for (const cv::Mat& m : s.input)
      first.push_back(net.Step(m));
    // The same last frame after another history reads differently ...
    net.Reset();
    for (int i = 0; i < 7; ++i)
      net.Step(s.input[0]);
    const std::vector<double> other = net.Step(s.input[7]);
    double diff = 0.0;
    for (std::size_t k = 0; k < other.size(); ++k)
      diff += std::abs(other[k] - first[7][k]);
    EXPECT_GT(diff, 1e-6) << ToString(arch);
    // ... and after a reset the sequence reads as it did the first time.
    net.Reset();
    for (std::size_t i = 0; i < s.input.size(); ++i) {
      const std::vector<double> again = net.Step(s.input[i]);
      for (std::size_t k = 0; k < again.size(); ++k)
        ASSERT_NEAR(again[k], first[i][k], 1e-9) << ToString(arch) << " frame " << i;
    }
  }
}

TEST(VolumeNet, SavedAndLoadedGivesIdenticalOutputsAndKeepsItsConfusion) {
  TempDir dir;
  VolumeNet net(Tiny(VolumeArch::kMultiFrame).net, 7);
  std::vector<std::vector<double>> confusion(20, std::vector<double>(20, 0.0));
  confusion[3][4] = 2.5;
  net.SetConfusion(confusion);
  net.Save(dir.path() / "m", {{"note", "test"}});
  VolumeNet loaded = VolumeNet::Load(dir.path() / "m");
  EXPECT_EQ(loaded.WeightsHash(), net.WeightsHash());
  EXPECT_EQ(loaded.config().Name(), "mf-det");
  EXPECT_EQ(loaded.config().window_stride, 2);
  EXPECT_EQ(loaded.info().at("note"), "test");
  EXPECT_DOUBLE_EQ(loaded.confusion()[3][4], 2.5);
  const VolumeSequence s = Filling(3, 4, 50, 150);
  for (const cv::Mat& m : s.input) {
    const auto a = net.Step(m), b = loaded.Step(m);
    for (std::size_t k = 0; k < a.size(); ++k)
      ASSERT_DOUBLE_EQ(a[k], b[k]);
  }
  // A detector's directory, or a confusion of the wrong shape, is refused by file and field.
  TempDir bad;
  net.Save(bad.path(), {});
  nlohmann::json j = ReadJsonFile(bad.path() / "model.json", "test model");
  j["confusion"] = {{1.0, 2.0}};
  decant::testing::WriteText(bad.path() / "model.json", j.dump());
  EXPECT_THROW_WITH(VolumeNet::Load(bad.path()), InputError, "model.json", "confusion", "20x20");
  j["kind"] = "detector";
  decant::testing::WriteText(bad.path() / "model.json", j.dump());
  EXPECT_THROW_WITH(VolumeNet::Load(bad.path()), InputError, "'kind'", "volume");
}

// A volume network names the detector it was trained on; that detector is found beside the
// network, else among the shipped models, and a name that is a path, or no name, finds nothing.
TEST(VolumeNet, FindsTheDetectorItWasTrainedOnBesideItOrAmongTheShippedModels) {
  TempDir root;
  const fs::path shipped = root.path() / "shipped", mine = root.path() / "mine";
  const auto model = [](const fs::path& dir, const nlohmann::json& info) {
    fs::create_directories(dir);
    WriteJsonFile(dir / "model.json", info);
  };
  model(shipped / "det-a", {{"kind", "detector"}});
  model(shipped / "det-b", {{"kind", "detector"}});
  model(mine / "det-b", {{"kind", "detector"}});
  model(mine / "vol-a", {{"kind", "volume"}, {"detector", "det-a"}});
  model(mine / "vol-b", {{"kind", "volume"}, {"detector", "det-b"}});
  model(mine / "vol-none", {{"kind", "volume"}});
  model(mine / "vol-path", {{"kind", "volume"}, {"detector", "../shipped/det-a"}});
  model(mine / "vol-missing", {{"kind", "volume"}, {"detector", "det-c"}});
  EXPECT_EQ(TrainedDetector(mine / "vol-a", shipped), shipped / "det-a");
  EXPECT_EQ(TrainedDetector(mine / "vol-b/", shipped), mine / "det-b") << "its own folder first";
  EXPECT_TRUE(TrainedDetector(mine / "vol-none", shipped).empty());
  EXPECT_TRUE(TrainedDetector(mine / "vol-path", shipped).empty());
  EXPECT_TRUE(TrainedDetector(mine / "vol-missing", shipped).empty());
  EXPECT_TRUE(TrainedDetector(mine / "no-such", shipped).empty());
  decant::testing::WriteText(mine / "vol-a" / "model.json", "{ not json");
  EXPECT_TRUE(TrainedDetector(mine / "vol-a", shipped).empty());
}

// Six pours for training, each filling from 20 k to 200 + 30 k ml.
std::vector<VolumeSequence> SixFillings() {
  std::vector<VolumeSequence> data;
  for (int k = 0; k < 6; ++k)
    data.push_back(Filling(10 + k, 40, 20.0 * k, 200 + 30.0 * k));
  return data;
}

TEST(VolumeTraining, TheNetworkLearnsToReadTheVolumeFromTheDetections) {
  TempDir dir;
  const std::vector<VolumeSequence> data = SixFillings();
  const std::vector<VolumeSequence> test = {Filling(30, 30, 10, 330)};
  VolumeTrainOptions o = Tiny(VolumeArch::kCnn);
  o.iterations = 200;
  o.batch = 16;
  o.learning_rate = 2e-3;
  VolumeNet net(o.net, o.seed);
  const double before = RunVolumeNet(net, test).rmse_ml;
  const DetectorTrainResult r = TrainVolume(net, data, o, dir.path(), false);
  ASSERT_EQ(r.iterations, 200);
  const VolumeRun after = RunVolumeNet(net, test);
  EXPECT_LT(after.rmse_ml, 40.0) << "before " << before;
  EXPECT_GT(before, 80.0);
  // The confusion counts every frame once (soft), by the reference's class.
  double total = 0.0, diagonal_band = 0.0;
  for (int k = 0; k < 20; ++k)
    for (int j = 0; j < 20; ++j) {
      total += after.confusion[k][j];
      if (std::abs(k - j) <= 2) diagonal_band += after.confusion[k][j];
    }
  EXPECT_NEAR(total, 30.0, 1e-6);
  EXPECT_GT(diagonal_band, 0.7 * total);
}

TEST(VolumeTraining, SoftTargetsAndABorrowedTowerLearnTheVolumeToo) {
  TempDir dir, dir2;
  const std::vector<VolumeSequence> data = SixFillings();
  const std::vector<VolumeSequence> test = {Filling(30, 30, 10, 330)};
  VolumeTrainOptions o = Tiny(VolumeArch::kCnn);
  o.iterations = 120;
  o.batch = 16;
  o.learning_rate = 2e-3;
  o.label_sigma_classes = 1.5;
  VolumeNet cnn(o.net, o.seed);
  TrainVolume(cnn, data, o, dir.path(), false);
  const double cnn_rmse = RunVolumeNet(cnn, test).rmse_ml;
  EXPECT_LT(cnn_rmse, 40.0);
  // The multi-frame network from the single-frame one's tower: its convolutions are the same
  // numbers, and a short fine-tuning reads the volume.
  VolumeTrainOptions mf = Tiny(VolumeArch::kMultiFrame);
  mf.iterations = 60;
  mf.batch = 8;
  mf.learning_rate = 2e-3;
  mf.label_sigma_classes = 1.5;
  VolumeNet net(mf.net, 9);
  const VolumeNet fresh(mf.net, 9);
  net.CopyTowerFrom(cnn);
  EXPECT_NE(net.WeightsHash(), fresh.WeightsHash());
  TrainVolume(net, data, mf, dir2.path(), false);
  EXPECT_LT(RunVolumeNet(net, test).rmse_ml, 50.0);
  VolumeTrainOptions other = mf;
  other.net.inputs = VolumeInputs::kDetectionRgb;
  VolumeNet rgb(other.net, 1);
  EXPECT_THROW_WITH(rgb.CopyTowerFrom(cnn), InputError, "another input");
  // A tower is convolutions alone: it fits a crop of another size, weight for weight (the shipped
  // LSTM networks read smaller crops than the single-frame ones whose towers they start from).
  VolumeTrainOptions larger = mf;
  larger.net.arch = VolumeArch::kLstm;
  larger.net.input_size_px = mf.net.input_size_px + 8;
  VolumeNet lstm(larger.net, 1);
  const VolumeNet lstm_fresh(larger.net, 1);
  lstm.CopyTowerFrom(cnn);
  EXPECT_NE(lstm.WeightsHash(), lstm_fresh.WeightsHash());
  lstm.CopyTowerFrom(lstm_fresh);
  EXPECT_EQ(lstm.WeightsHash(), lstm_fresh.WeightsHash()) << "only the tower differed";
  o.label_sigma_classes = 11;
  EXPECT_THROW_WITH(o.Validate(), InputError, "label_sigma_classes");
}

TEST(VolumeTraining, AResumedRunEndsWithTheWeightsOfAnUninterruptedOne) {
  for (VolumeArch arch : {VolumeArch::kMultiFrame, VolumeArch::kLstm}) {
    const std::vector<VolumeSequence> data = {Filling(20, 12, 0, 200), Filling(21, 9, 50, 300)};
    const VolumeTrainOptions o = Tiny(arch);
    TempDir straight_dir, resumed_dir;
    VolumeNet straight(o.net, o.seed);
    TrainVolume(straight, data, o, straight_dir.path(), false);
    std::atomic<bool> cancel{false};
    VolumeNet first(o.net, o.seed);
    const DetectorTrainResult r1 = TrainVolume(
        first, data, o, resumed_dir.path(), false,
        [&](const DetectorTrainProgress& p) { cancel = p.iteration >= 2; }, &cancel);
    EXPECT_TRUE(r1.cancelled);
    VolumeNet second(o.net, 999);
    const DetectorTrainResult r2 = TrainVolume(second, data, o, resumed_dir.path(), true);
    EXPECT_EQ(r2.resumed_from, 2);
    EXPECT_EQ(second.WeightsHash(), straight.WeightsHash()) << ToString(arch);
    VolumeTrainOptions other = o;
    other.learning_rate = 2e-3;
    EXPECT_THROW_WITH(TrainVolume(second, data, other, resumed_dir.path(), true), InputError,
                      "other options");
  }
}

TEST(VolumeTraining, BadDataIsRefusedAndTheChangingFramesAreFound) {
  TempDir dir;
  const VolumeTrainOptions o = Tiny(VolumeArch::kCnn);
  VolumeNet net(o.net, 1);
  VolumeSequence nan = Filling(1, 4, 0, 100);
  nan.volume_ml[2] = NAN;
  EXPECT_THROW_WITH(TrainVolume(net, {nan}, o, dir.path(), false), InputError, "frame 2",
                    "not a number");
  VolumeSequence rgb = Filling(1, 4, 0, 100, 4);
  EXPECT_THROW_WITH(TrainVolume(net, {rgb}, o, dir.path(), false), InputError, "frame 0",
                    "1 8-bit channels");
  // Still, then pouring from frame 10 to 19, then still.
  std::vector<double> v(30, 100.0);
  for (int i = 10; i < 30; ++i)
    v[i] = 100.0 + 10.0 * std::min(i - 9, 10);
  const FrameRange r = ChangingFrames(v, 3.0, 2);
  EXPECT_EQ(r.first, 8);
  EXPECT_EQ(r.last, 20);
  const FrameRange none = ChangingFrames(std::vector<double>(10, 50.0));
  EXPECT_GT(none.first, none.last);
}

TEST(VolumeInput, CropsResizesAndStacksTheChannelsTheNetworkNeeds) {
  cv::Mat det(120, 160, CV_32FC1, cv::Scalar(0.0f));
  det(cv::Rect(40, 40, 40, 40)).setTo(1.0f);
  cv::Mat bgr(120, 160, CV_8UC3, cv::Scalar(10, 20, 30));
  cv::Mat depth(120, 160, CV_16UC1, cv::Scalar(900));
  depth(cv::Rect(40, 40, 40, 20)).setTo(860);  // the container's near wall
  depth(cv::Rect(40, 60, 40, 20)).setTo(0);    // no depth there
  const cv::Rect roi(40, 40, 80, 80);
  const cv::Mat d = MakeVolumeInput(VolumeInputs::kDetection, 32, roi, det);
  ASSERT_EQ(d.type(), CV_8UC1);
  EXPECT_EQ(d.at<unsigned char>(4, 4), 255);  // the liquid, top left of the crop
  EXPECT_EQ(d.at<unsigned char>(28, 28), 0);
  const cv::Mat c = MakeVolumeInput(VolumeInputs::kDetectionRgb, 32, roi, det, bgr);
  ASSERT_EQ(c.type(), CV_8UC4);
  EXPECT_EQ(c.at<cv::Vec4b>(20, 20), cv::Vec4b(0, 10, 20, 30));
  const cv::Mat z = MakeVolumeInput(VolumeInputs::kDetectionDepth, 32, roi, det, {}, depth);
  ASSERT_EQ(z.type(), CV_8UC2);
  // Relative to the crop's median (900 mm): 40 mm nearer reads 20 levels lower; missing is 0.
  EXPECT_EQ(z.at<cv::Vec2b>(2, 2)[1], 108);
  EXPECT_EQ(z.at<cv::Vec2b>(10, 2)[1], 0);
  EXPECT_EQ(z.at<cv::Vec2b>(28, 28)[1], 128);
  EXPECT_THROW_WITH(MakeVolumeInput(VolumeInputs::kDetectionRgb, 32, roi, det), InputError,
                    "colour image");
  EXPECT_THROW_WITH(MakeVolumeInput(VolumeInputs::kDetection, 32, cv::Rect(100, 100, 80, 80), det),
                    InputError, "outside the detection");
}

}  // namespace
}  // namespace decant::learning
