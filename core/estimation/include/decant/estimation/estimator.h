// The volume estimator stage, beside its family: the interface the engine runs once per frame,
// and the choice of estimator by the paper's names.
//
// Implementations: the model-based HMM (estimation::ModelBasedObserver into a HistogramFilter) on
// thermal labels or on a colour network's soft detections, and the model-free volume network
// (learning::VolumeNet through estimation::ModelFreeObserver). stages::MakeEstimator builds them
// from the located container, for the engine and for evaluation's replays alike.
#pragma once

#include <string>
#include <vector>

#include <opencv2/core/mat.hpp>

#include "decant/estimation/hmm.h"
#include "decant/sensors/frame.h"

namespace decant::estimation {

// The paper's three estimators: the model-based HMM on thermal labels, on a colour network's soft
// detections, and the model-free volume network on those detections (which needs neither a
// thermal camera nor the container's model).
enum class EstimatorKind { kModelBasedThermal, kModelBasedDetector, kModelFree };
// "model-based-thermal", "model-based-detector", "model-free": the one place they are spelled.
const char* ToString(EstimatorKind kind);
// Throws InputError naming the spelling and the choices.
EstimatorKind EstimatorKindFromString(const std::string& name);
// "model-based-thermal, model-based-detector or model-free", for messages.
std::string EstimatorKindChoices();
std::vector<std::string> EstimatorKindNames();
inline bool IsModelBased(EstimatorKind kind) {
  return kind != EstimatorKind::kModelFree;
}

// One frame in, the filter's estimate out. Not copied or moved: the engine owns it for a pour.
class VolumeEstimator {
 public:
  VolumeEstimator() = default;
  virtual ~VolumeEstimator() = default;
  VolumeEstimator(const VolumeEstimator&) = delete;
  VolumeEstimator& operator=(const VolumeEstimator&) = delete;
  // `labels` are the detector's output for `frame` (empty when it had none).
  virtual Estimate Update(const cv::Mat& labels, const sensors::Frame& frame) = 0;
  virtual const std::vector<double>& posterior() const = 0;
  // Which frame channels it reads itself, beyond the detector's labels (dataset::Channel bits:
  // 1 RGB, 2 depth, 4 thermal).
  virtual unsigned channels() const { return 0u; }
};

}  // namespace decant::estimation
