#include "decant/stages/stages.h"

#include <cmath>
#include <optional>
#include <vector>

#include <opencv2/imgproc.hpp>

#include "decant/base/error.h"
#include "decant/base/number_format.h"
#include "decant/estimation/model_free.h"
#include "decant/estimation/outflow.h"
#include "decant/learning/network_detector.h"
#include "decant/learning/volume_net.h"

namespace decant::stages {
namespace fs = std::filesystem;
using estimation::EstimatorKind;
using perception::DetectorKind;

namespace {

learning::DetectorArch ArchOf(DetectorKind kind) {
  switch (kind) {
    case DetectorKind::kCnn:
      return learning::DetectorArch::kCnn;
    case DetectorKind::kMultiFrame:
      return learning::DetectorArch::kMultiFrame;
    default:
      return learning::DetectorArch::kLstm;
  }
}

class ThermalDetector final : public perception::LiquidDetector {
 public:
  explicit ThermalDetector(const StageSetup& s)
      : labeller_(s.cameras->rgb, s.cameras->thermal, s.cameras->thermal_scale, s.calibration,
                  s.located->X_WR.translation().z(), s.container->cavity().rim_height_m(),
                  s.located->regions, s.options->labels) {
    if (s.options->stream_filter_px > 1)
      kernel_ = cv::getStructuringElement(cv::MORPH_RECT, {s.options->stream_filter_px, 1});
  }
  cv::Matx33d ThermalToRgb() const override { return labeller_.thermal_to_rgb(); }
  unsigned channels() const override { return 4u; }
  cv::Mat Detect(const sensors::Frame& frame) override {
    if (frame.thermal.empty()) return {};
    cv::Mat mask = labeller_.Label(frame.thermal).mask;
    if (kernel_.empty()) return mask;
    cv::Mat opened;
    cv::morphologyEx(mask, opened, cv::MORPH_OPEN, kernel_);
    return opened;
  }

 private:
  perception::ThermalLabeller labeller_;
  cv::Mat kernel_ = cv::Mat();
};

// The camera that saw the labels when it is not the RGB one: thermal labels registered from the
// cameras' geometry (with a calibration file, the thermal camera's pose may be only nominal, and
// the labels are taken as seen from the RGB camera, as the paper does).
std::optional<estimation::LabelCamera> LabelledBy(const StageSetup& s) {
  if (IsNetwork(s.options->detector) || !s.cameras->has_thermal || !s.calibration.empty())
    return std::nullopt;
  return estimation::LabelCamera{
      s.cameras->thermal, perception::SurfaceRegistration(s.cameras->rgb, s.cameras->thermal,
                                                          s.located->X_WR.translation().z(),
                                                          s.container->cavity().rim_height_m())
                              .thermal_to_rgb};
}

// The estimators' filter, with the source's outflow prior (outflow.h) when the options name one.
class Filter {
 public:
  explicit Filter(const StageSetup& s)
      : filter_(LoadTransition(s.options->transition, s.options->bins, s.cameras->frame_rate_hz)),
        scale_(s.options->likelihood_scale) {
    if (s.options->outflow.empty()) return;
    if (!s.source_ml)
      throw InputError("outflow prior '" + s.options->outflow.string() +
                       "': needs the volume in the source at the start (the operator's "
                       "--initial-ml, or the recording's initial_volume_ml)");
    outflow_.emplace(estimation::OutflowModel::Load(s.options->outflow), *s.source_ml,
                     s.cameras->frame_rate_hz, s.options->outflow_weight);
  }
  estimation::Estimate Update(std::vector<double> log_likelihood, const sensors::Frame& frame) {
    if (scale_ != 1.0) {
      for (double& l : log_likelihood)
        l *= scale_;
    }
    if (!outflow_) return filter_.Update(log_likelihood);
    return filter_.Update(log_likelihood,
                          outflow_->Step(frame.wrist_angle_rad, filter_.transition().bins()),
                          outflow_->weight());
  }
  // A frame with no observation: the prediction alone.
  estimation::Estimate Skip(const sensors::Frame& frame) {
    return Update(std::vector<double>(filter_.transition().bins().count, NAN), frame);
  }
  const std::vector<double>& posterior() const { return filter_.posterior(); }

 private:
  estimation::HistogramFilter filter_;
  double scale_;
  std::optional<estimation::OutflowPrior> outflow_;
};

class ModelBasedEstimator final : public estimation::VolumeEstimator {
 public:
  explicit ModelBasedEstimator(const StageSetup& s) : ModelBasedEstimator(s, LabelledBy(s)) {}
  ModelBasedEstimator(const StageSetup& s, const std::optional<estimation::LabelCamera>& by)
      : observer_(*s.container, s.located->X_WR, s.cameras->rgb, s.options->bins, s.options->table,
                  by ? &*by : nullptr),
        filter_(s) {}
  estimation::Estimate Update(const cv::Mat& labels, const sensors::Frame& frame) override {
    if (labels.empty()) return filter_.Skip(frame);
    return filter_.Update(observer_.LogLikelihood(labels), frame);
  }
  const std::vector<double>& posterior() const override { return filter_.posterior(); }

 private:
  estimation::ModelBasedObserver observer_;
  Filter filter_;
};

// The model-free estimator: the detections (and colour or depth) cropped around the located
// container into a volume network, its class distribution through P(v | v~) into the filter.
class ModelFreeEstimator final : public estimation::VolumeEstimator {
 public:
  explicit ModelFreeEstimator(const StageSetup& s)
      : net_(learning::VolumeNet::Load(s.options->volume_model)),
        observer_(learning::ObservationCounts(net_), net_.config().max_ml, s.options->bins),
        roi_(perception::DetectionRoi(s.located->regions, s.options->roi)),
        filter_(s) {}
  estimation::Estimate Update(const cv::Mat& labels, const sensors::Frame& frame) override {
    if (labels.empty()) return filter_.Skip(frame);
    const learning::VolumeNetConfig& c = net_.config();
    cv::Mat input;
    try {
      input = learning::MakeVolumeInput(c.inputs, c.input_size_px, roi_, labels, frame.rgb,
                                        frame.depth_mm);
    } catch (const InputError&) {
      // A frame without the colour or depth the network needs: no observation this frame.
      return filter_.Skip(frame);
    }
    return filter_.Update(observer_.LogLikelihood(net_.Step(input)), frame);
  }
  const std::vector<double>& posterior() const override { return filter_.posterior(); }
  unsigned channels() const override {
    return net_.config().inputs == learning::VolumeInputs::kDetectionDepth ? 1u | 2u : 1u;
  }

 private:
  learning::VolumeNet net_;
  estimation::ModelFreeObserver observer_;
  cv::Rect roi_;
  Filter filter_;
};

}  // namespace

void StageOptions::Validate() const {
  if (IsNetwork(detector)) {
    if (detector_model.empty())
      throw InputError(std::string("detector '") + ToString(detector) +
                       "': needs a model directory (detector_model)");
    if (!fs::exists(detector_model / "model.json"))
      throw InputError("detector_model '" + detector_model.string() + "': no model.json there");
  }
  roi.Validate();
  const bool reads_network = estimator != EstimatorKind::kModelBasedThermal;
  if (reads_network && !IsNetwork(detector))
    throw InputError(std::string("estimator '") + ToString(estimator) +
                     "': reads a colour network's detections; detector '" + ToString(detector) +
                     "' is not one (lstm, cnn or mf)");
  if (!reads_network && IsNetwork(detector))
    throw InputError(
        std::string("estimator '") + ToString(estimator) + "': reads thermal labels; detector '" +
        ToString(detector) +
        "' is a colour network (its estimator: " + ToString(EstimatorKind::kModelBasedDetector) +
        " or " + ToString(EstimatorKind::kModelFree) + ")");
  if (estimator == EstimatorKind::kModelFree) {
    if (volume_model.empty())
      throw InputError(std::string("estimator '") + ToString(estimator) +
                       "': needs a volume network (volume_model)");
    // A missing or unreadable model, or one of another kind or range.
    const double max_ml = learning::VolumeNet::ReadConfig(volume_model).max_ml;
    if (max_ml < bins.max_ml - 1e-9)
      throw InputError("volume_model '" + volume_model.string() + "': covers 0-" +
                       Fixed(max_ml, 4) + " ml, less than the bins' " + Fixed(bins.max_ml, 4));
  }
  bins.Validate();
  table.Validate();
  labels.Validate();
  if (!transition.empty()) {
    if (!fs::exists(transition))
      throw InputError("transition '" + transition.string() + "': no such file");
    (void)LoadTransition(transition, bins, 30.0);  // unreadable, malformed or of other bins
  }
  if (!outflow.empty()) {
    if (!reads_network)
      throw InputError("outflow '" + outflow.string() +
                       "': goes with the colour estimators (model-based-detector, model-free); "
                       "the thermal estimate is the paper's, from the labels alone");
    if (!fs::exists(outflow)) throw InputError("outflow '" + outflow.string() + "': no such file");
    (void)estimation::OutflowModel::Load(outflow);  // unreadable, malformed or out of range
    if (!(outflow_weight > 0.0 && outflow_weight <= 1.0))
      throw InputError("outflow_weight = " + std::to_string(outflow_weight) + ": expected (0, 1]");
  }
  if (!(likelihood_scale > 0.0 && likelihood_scale <= 1.0))
    throw InputError("likelihood_scale = " + std::to_string(likelihood_scale) +
                     ": expected (0, 1]");
  if (stream_filter_px < 0 || stream_filter_px > 101)
    throw InputError("stream_filter_px = " + std::to_string(stream_filter_px) +
                     ": expected 0..101");
  // Last, once every model.json has been read and every option checked (a refusal needs no
  // libtorch): the networks themselves, for weights that do not fit their architecture.
  if (IsNetwork(detector)) (void)learning::DetectorNet::Load(detector_model, ArchOf(detector));
  if (estimator == EstimatorKind::kModelFree) (void)learning::VolumeNet::Load(volume_model);
}

namespace {
std::string BinsText(const estimation::VolumeBins& b) {
  return std::to_string(b.count) + " over " + Shortest(b.min_ml) + "-" + Shortest(b.max_ml) + " ml";
}
}  // namespace

estimation::TransitionModel LoadTransition(const fs::path& file, const estimation::VolumeBins& bins,
                                           double frame_rate_hz) {
  estimation::TransitionModel t = file.empty()
                                      ? estimation::TransitionModel::Default(bins, frame_rate_hz)
                                      : estimation::TransitionModel::Load(file);
  if (!(t.bins() == bins))
    throw InputError("transition '" + file.string() + "': its bins (" + BinsText(t.bins()) +
                     ") differ from the estimator's (" + BinsText(bins) + ")");
  return t;
}

std::unique_ptr<perception::LiquidDetector> MakeDetector(const StageSetup& setup) {
  const StageOptions& o = *setup.options;
  if (!IsNetwork(o.detector)) return std::make_unique<ThermalDetector>(setup);
  return std::make_unique<learning::NetworkDetector>(
      learning::DetectorNet::Load(o.detector_model, ArchOf(o.detector)),
      perception::DetectionRoi(setup.located->regions, o.roi));
}

std::unique_ptr<estimation::VolumeEstimator> MakeEstimator(const StageSetup& setup) {
  switch (setup.options->estimator) {
    case EstimatorKind::kModelFree:
      return std::make_unique<ModelFreeEstimator>(setup);
    case EstimatorKind::kModelBasedThermal:
    case EstimatorKind::kModelBasedDetector:
      break;
  }
  return std::make_unique<ModelBasedEstimator>(setup);
}

DetectorKind DetectorKindOfModel(const fs::path& model_dir) {
  switch (learning::DetectorNet::Load(model_dir).config().arch) {
    case learning::DetectorArch::kCnn:
      return DetectorKind::kCnn;
    case learning::DetectorArch::kMultiFrame:
      return DetectorKind::kMultiFrame;
    case learning::DetectorArch::kLstm:
      break;
  }
  return DetectorKind::kLstm;
}

std::string DefaultDetectorModel(DetectorKind kind) {
  if (!IsNetwork(kind))
    throw InputError(std::string("detector '") + ToString(kind) + "' is not a colour network");
  return kind == DetectorKind::kLstm ? "detector-lstm-ft4"
                                     : "detector-" + std::string(ToString(kind));
}

std::string DefaultVolumeModel() {
  return "mf-det-ft4";
}

}  // namespace decant::stages
