// The stage registry: what a choice needs is refused before a pour or a replay starts, a model's
// architecture names its detector kind, and the stages it builds read what they say they read.
#include "decant/stages/stages.h"

#include <gtest/gtest.h>
#include <opencv2/core.hpp>

#include <cmath>

#include "decant/base/error.h"
#include "decant/estimation/outflow.h"
#include "decant/learning/network_detector.h"
#include "decant/learning/volume_net.h"
#include "decant/sensors/regions.h"
#include "support/test_support.h"

namespace decant::stages {
namespace {

namespace fs = std::filesystem;
using estimation::EstimatorKind;
using perception::DetectorKind;

fs::path Model(const std::string& name) {
  return testing::ResourceDir() / "models" / name;
}

StageOptions Networks(EstimatorKind estimator) {
  StageOptions o;
  o.detector = DetectorKind::kLstm;
  o.detector_model = Model("detector-lstm");
  o.estimator = estimator;
  if (estimator == EstimatorKind::kModelFree) o.volume_model = Model("mf-det");
  return o;
}

// A container located in the middle of a 640 x 480 RGB image.
perception::LocateResult LocatedInTheMiddle() {
  perception::LocateResult located;
  located.status = perception::LocateStatus::kOk;
  located.regions = cv::Mat::zeros(480, 640, CV_8UC1);
  located.regions(cv::Rect(270, 260, 100, 120)).setTo(sensors::kRegionInner);
  return located;
}

TEST(StageOptions, EachChoicesNeedsAreCheckedBeforeAnythingRuns) {
  StageOptions thermal;
  EXPECT_NO_THROW(thermal.Validate());
  EXPECT_NO_THROW(Networks(EstimatorKind::kModelBasedDetector).Validate());
  EXPECT_NO_THROW(Networks(EstimatorKind::kModelFree).Validate());

  StageOptions o = thermal;
  o.estimator = EstimatorKind::kModelFree;
  EXPECT_THROW_WITH(o.Validate(), InputError, "reads a colour network's detections",
                    "'thermal' is not one");
  o = Networks(EstimatorKind::kModelBasedThermal);
  EXPECT_THROW_WITH(o.Validate(), InputError, "reads thermal labels", "is a colour network");
  o = Networks(EstimatorKind::kModelBasedDetector);
  o.detector_model.clear();
  EXPECT_THROW_WITH(o.Validate(), InputError, "detector 'lstm'", "needs a model directory");
  o = Networks(EstimatorKind::kModelBasedDetector);
  o.detector = DetectorKind::kCnn;  // an LSTM-CNN's weights chosen as the single-frame CNN
  EXPECT_THROW_WITH(o.Validate(), InputError, "detector-lstm");
  o = Networks(EstimatorKind::kModelFree);
  o.volume_model.clear();
  EXPECT_THROW_WITH(o.Validate(), InputError, "needs a volume network (volume_model)");
  o = Networks(EstimatorKind::kModelFree);
  o.bins.max_ml = 500.0;  // the network reads 0-400 ml
  EXPECT_THROW_WITH(o.Validate(), InputError, "mf-det", "covers 0-400", "less than the bins' 500");
  o = thermal;
  o.stream_filter_px = 102;
  EXPECT_THROW_WITH(o.Validate(), InputError, "stream_filter_px = 102");
  o = thermal;
  o.transition = "/nonexistent/transition.json";
  EXPECT_THROW_WITH(o.Validate(), InputError, "transition", "no such file");
  // A transition of other bins than the estimator's, or not one at all, is refused here too,
  // before a pour starts rather than as it starts.
  testing::TempDir tmp;
  o.transition = tmp / "ten.json";
  testing::WriteText(o.transition,
                     estimation::TransitionModel::Default({0.0, 400.0, 10}, 30.0).ToJson().dump());
  EXPECT_THROW_WITH(o.Validate(), InputError, "ten.json",
                    "its bins (10 over 0-400 ml) differ from the estimator's (20 over 0-400 ml)");
  testing::WriteText(o.transition, "[1, 2]");
  EXPECT_THROW_WITH(o.Validate(), InputError, "ten.json");
  testing::WriteText(o.transition,
                     estimation::TransitionModel::Default(o.bins, 30.0).ToJson().dump());
  EXPECT_NO_THROW(o.Validate());
  // The outflow prior goes with the colour estimators, from a file that is there.
  o = thermal;
  o.outflow = testing::ResourceDir() / "sim" / "outflow.json";
  EXPECT_THROW_WITH(o.Validate(), InputError, "goes with the colour estimators");
  o = Networks(EstimatorKind::kModelFree);
  o.outflow = tmp / "no-outflow.json";
  EXPECT_THROW_WITH(o.Validate(), InputError, "no-outflow.json", "no such file");
  o.outflow = testing::ResourceDir() / "sim" / "outflow.json";
  EXPECT_NO_THROW(o.Validate());
  o.likelihood_scale = 0.0;
  EXPECT_THROW_WITH(o.Validate(), InputError, "likelihood_scale = 0");
}

TEST(DetectorKindOfModel, IsTheModelsArchitecture) {
  EXPECT_EQ(DetectorKindOfModel(Model("detector-lstm")), DetectorKind::kLstm);
  EXPECT_EQ(DetectorKindOfModel(Model("detector-cnn")), DetectorKind::kCnn);
  EXPECT_EQ(DetectorKindOfModel(Model("detector-mf")), DetectorKind::kMultiFrame);
  EXPECT_THROW_WITH(DetectorKindOfModel("/nonexistent/model"), InputError, "/nonexistent/model");
}

// What a colour network kind means when no model is named is a shipped model of that kind; the
// LSTM-CNN's is the fine-tuned one.
TEST(DefaultDetectorModel, IsAShippedModelOfThatKind) {
  EXPECT_EQ(DefaultDetectorModel(DetectorKind::kLstm), "detector-lstm-ft4");
  for (DetectorKind kind : {DetectorKind::kLstm, DetectorKind::kCnn, DetectorKind::kMultiFrame})
    EXPECT_EQ(DetectorKindOfModel(Model(DefaultDetectorModel(kind))), kind);
  EXPECT_THROW_WITH(DefaultDetectorModel(DetectorKind::kThermal), InputError, "thermal");
}

TEST(DefaultVolumeModel, IsTheMultiFrameNetworkOnDetectionsAndReadsTheDefaultDetector) {
  const fs::path volume = Model(DefaultVolumeModel());
  ASSERT_TRUE(fs::exists(volume / "model.json")) << volume;
  // The paper's choice: the multi-frame CNN on the detections alone.
  EXPECT_EQ(learning::VolumeNet::Load(volume).config().Name(), "mf-det");
  // It reads the detections of the detector it was trained on, which is the one a pour defaults to.
  EXPECT_EQ(learning::TrainedDetector(volume, testing::ResourceDir() / "models").filename(),
            DefaultDetectorModel(DetectorKind::kLstm));
}

TEST(ShippedModels, AllNineVolumeVariantsAreShippedAndEveryModelFitsItsBudget) {
  // The paper's nine model-free networks, each under its own name.
  for (const char* arch : {"cnn", "mf", "lstm"})
    for (const char* inputs : {"det", "rgb", "depth"}) {
      const std::string name = std::string(arch) + "-" + inputs;
      ASSERT_TRUE(fs::exists(Model(name) / "model.json")) << name << " is not shipped";
      EXPECT_EQ(learning::VolumeNet::Load(Model(name)).config().Name(), name);
    }
  // Each model at most 20 MB, all of them together at most 100 MB.
  std::uintmax_t total = 0;
  for (const auto& model : fs::directory_iterator(testing::ResourceDir() / "models")) {
    if (!model.is_directory()) continue;
    std::uintmax_t bytes = 0;
    for (const auto& file : fs::recursive_directory_iterator(model.path()))
      if (file.is_regular_file()) bytes += file.file_size();
    EXPECT_LE(bytes, 20'000'000u) << model.path().filename();
    total += bytes;
  }
  EXPECT_LE(total, 100'000'000u);
}

TEST(MakeStages, TheNetworksReadTheChannelsTheySayAndAFrameWithoutDetectionsIsSkipped) {
  const perception::LocateResult located = LocatedInTheMiddle();
  sensors::RigCameras cameras;
  const StageOptions options = Networks(EstimatorKind::kModelFree);
  const StageSetup setup{&cameras, "", nullptr, &located, &options, std::nullopt};

  const auto detector = MakeDetector(setup);
  EXPECT_EQ(detector->channels(), 1u);  // RGB only
  const auto estimator = MakeEstimator(setup);
  EXPECT_EQ(estimator->channels(), 1u);  // mf-det reads the detections alone

  sensors::Frame frame;
  frame.rgb = cv::Mat(480, 640, CV_8UC3, cv::Scalar(90, 120, 150));
  const cv::Mat detections = detector->Detect(frame);
  ASSERT_EQ(detections.size(), frame.rgb.size());
  EXPECT_EQ(cv::countNonZero(detections(cv::Rect(0, 0, 60, 60))), 0) << "outside the region";
  EXPECT_TRUE(estimator->Update(cv::Mat(), frame).skipped);
  const estimation::Estimate e = estimator->Update(detections, frame);
  EXPECT_FALSE(e.skipped);
  EXPECT_TRUE(std::isfinite(e.median_ml));
  EXPECT_EQ(estimator->posterior().size(), static_cast<std::size_t>(options.bins.count));
}

// The outflow prior: the estimate rises as the wrist tilts past the cup's lip, though the network
// (all but silenced here) sees nothing; without the volume in the source it is refused.
TEST(MakeStages, AnOutflowPriorCarriesTheEstimateUpAsTheWristPoursAndNeedsTheSourcesVolume) {
  const perception::LocateResult located = LocatedInTheMiddle();
  sensors::RigCameras cameras;
  StageOptions with = Networks(EstimatorKind::kModelFree);
  with.outflow = testing::ResourceDir() / "sim" / "outflow.json";
  with.bins.count = 100;
  with.likelihood_scale = 0.001;
  StageOptions without = with;
  without.outflow.clear();
  EXPECT_THROW_WITH(MakeEstimator({&cameras, "", nullptr, &located, &with, std::nullopt}),
                    InputError, "needs the volume in the source");
  const StageSetup a{&cameras, "", nullptr, &located, &with, 350.0};
  const StageSetup b{&cameras, "", nullptr, &located, &without, 350.0};
  const auto detector = MakeDetector(a);
  const auto poured = MakeEstimator(a);
  const auto plain = MakeEstimator(b);
  sensors::Frame frame;
  frame.rgb = cv::Mat(480, 640, CV_8UC3, cv::Scalar(90, 120, 150));
  const cv::Mat detections = detector->Detect(frame);
  // Up to 75 degrees in 1.3 s, then on at 3 degrees a second: past the lip after about 2 s.
  std::vector<double> wrist;
  for (int t = 0; t < 150; ++t)
    wrist.push_back(std::min(1.309, t / 30.0) + std::max(0.0, t / 30.0 - 1.309) * 0.052);
  const std::vector<double> model =
      estimation::OutflowModel::Load(with.outflow).Predict(350.0, 30.0, wrist);
  estimation::Estimate e, p;
  for (int t = 0; t < 150; ++t) {
    frame.wrist_angle_rad = wrist[t];
    e = poured->Update(detections, frame);
    p = plain->Update(detections, frame);
    if (t % 30 == 29) {
      EXPECT_NEAR(e.mean_ml, model[t], 12.0) << "frame " << t;
    }
  }
  EXPECT_GT(model.back(), 100.0);
  EXPECT_GT(std::abs(p.mean_ml - model.back()), 30.0) << "the filter without it";
}

}  // namespace
}  // namespace decant::stages
