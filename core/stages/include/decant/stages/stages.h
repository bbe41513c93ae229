// The one registry of the pipeline's stages: the liquid detector (perception::LiquidDetector) and
// the volume estimator (estimation::VolumeEstimator), each built from its typed choice
// (perception::DetectorKind, estimation::EstimatorKind) and what a pour knows of its rig and its
// target. The engine builds its live stages here; evaluation (`decant-cli estimate`, `evaluate`)
// replays a recording through the same ones, so a pour and its replay see the same detector and
// the same estimator. (The one exception: the model-based thermal estimate offline reads the
// sequence's recorded labels, corrected where a person corrected them, not the thermal images.)
//
// A new detector or estimator is one more enum value in its family and one more case here.
// No libtorch header: the networks stay behind decant::learning.
#pragma once

#include <filesystem>
#include <memory>
#include <optional>
#include <string>

#include "decant/estimation/estimator.h"
#include "decant/estimation/hmm.h"
#include "decant/estimation/model_based.h"
#include "decant/estimation/outflow.h"
#include "decant/geometry/container.h"
#include "decant/perception/container_locator.h"
#include "decant/perception/liquid_detector.h"
#include "decant/perception/thermal_labels.h"
#include "decant/sensors/frame_source.h"

namespace decant::stages {

struct StageOptions {
  perception::DetectorKind detector = perception::DetectorKind::kThermal;
  std::filesystem::path detector_model;  // a network detector's model directory
  perception::RoiOptions roi;            // where a network looks
  // model-based-thermal goes with the thermal detector; model-based-detector and model-free
  // (volume_model) with a network detector.
  estimation::EstimatorKind estimator = estimation::EstimatorKind::kModelBasedThermal;
  std::filesystem::path volume_model;  // model-free: a volume network's model directory
  estimation::VolumeBins bins;         // the paper's 0-400 ml in 20 bins
  estimation::ObservationTable table;
  std::filesystem::path transition;  // a learned transition model; empty: the default
  // The source's outflow prior (estimation::OutflowModel, `decant-cli train-outflow`): the filter
  // also carries the volume up by what the wrist's angle pours. Empty: none (the paper's filter).
  // It needs StageSetup::source_ml.
  std::filesystem::path outflow;
  double outflow_weight = estimation::kDefaultOutflowWeight;  // OutflowPrior's weight; (0, 1]
  // The observation's log-likelihood is scaled by this before the filter takes it: a network's
  // readings of successive frames are far from independent (overlapping windows, one scene), and
  // at 1 the filter counts thirty a second as thirty independent pieces of evidence. (0, 1].
  double likelihood_scale = 1.0;
  perception::ThermalLabelOptions labels;
  // Thermal labels narrower than this (pixels, horizontally) are dropped before the observation:
  // the falling stream crosses the container's opening in front of the surface, and taken for
  // surface it makes the model-based estimate run ahead. 0 keeps everything; [0, 101].
  int stream_filter_px = 0;

  // Throws InputError naming the field: a detector and estimator that do not go together, a
  // model that is missing, of another architecture or covers fewer ml than the bins (the models
  // are loaded to check them, so that a pour is refused before it starts).
  void Validate() const;
};

// What the stages are built against. Everything pointed to must outlive the call only.
struct StageSetup {
  const sensors::RigCameras* cameras = nullptr;
  std::string calibration;  // the rig's thermal-to-RGB YAML; empty: the cameras' geometry
  const geometry::Container* container = nullptr;
  const perception::LocateResult* located = nullptr;  // must be ok()
  const StageOptions* options = nullptr;
  // What the source held at the start (the operator's word, or the recording's): the outflow
  // prior needs it; unset, a pour with one is refused.
  std::optional<double> source_ml;
};

// The filter's transition: the learned one in `file`, else (empty) the pour prior at the
// cameras' frame rate. Throws InputError naming the file when it is unreadable, malformed or of
// other bins than `bins`. The live stages, StageOptions::Validate and the offline thermal estimate
// all read it here.
estimation::TransitionModel LoadTransition(const std::filesystem::path& file,
                                           const estimation::VolumeBins& bins,
                                           double frame_rate_hz);

std::unique_ptr<perception::LiquidDetector> MakeDetector(const StageSetup& setup);
std::unique_ptr<estimation::VolumeEstimator> MakeEstimator(const StageSetup& setup);

// The detector kind of the network in a model directory (its model.json's architecture); throws
// InputError naming the file.
perception::DetectorKind DetectorKindOfModel(const std::filesystem::path& model_dir);

// The shipped model (a name under resources/models) a colour network kind means when no model
// is named: the LSTM-CNN's is "detector-lstm-ft4" (detector-lstm fine-tuned on new pours, on
// container meshes, on roughened meshes and on random shapes: of the shipped LSTM-CNNs the one
// that pours best; "detector-lstm-ft5", tuned further to call fewer pixels liquid, ranks unseen
// meshes' pixels better but pours worse), the others "detector-cnn" and "detector-mf".
// A volume network reads the detector it was trained on, whatever this says.
std::string DefaultDetectorModel(perception::DetectorKind kind);

// The shipped volume network model-free means when none is named: "mf-det-ft4", the paper's
// choice (the multi-frame CNN on detections alone) continued on the default detector's
// detections, which it reads.
std::string DefaultVolumeModel();

}  // namespace decant::stages
