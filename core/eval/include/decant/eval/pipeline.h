// The offline pipeline over recorded sequences: thermal labels, the paper's ground truth
// (thermal labels, model-based observation, Viterbi, then a linear correction fitted to the
// sequence's static scale readings), the online estimators run over recordings, and their
// errors. Everything it writes goes beside the sequence's originals: labels/, groundtruth.csv,
// estimates/<method>.csv.
#pragma once

#include <array>
#include <filesystem>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "decant/dataset/sequence.h"
#include "decant/estimation/estimator.h"
#include "decant/estimation/hmm.h"
#include "decant/estimation/model_based.h"
#include "decant/estimation/outflow.h"
#include "decant/geometry/container.h"
#include "decant/perception/container_locator.h"
#include "decant/perception/liquid_detector.h"
#include "decant/perception/thermal_labels.h"

namespace decant::eval {

// The container a sequence was recorded with: an explicit mesh, a built-in id, the meta's id,
// or the mesh the simulator copied into the sequence (truth.target_mesh, a name inside it).
geometry::Container SequenceContainer(const dataset::SequenceReader& sequence,
                                      const std::filesystem::path& resources,
                                      const std::string& id = "", const std::string& mesh = "");

struct LabelStats {
  int frames = 0;
  int frames_with_liquid = 0;      // frames whose true mask has liquid
  std::optional<double> mean_iou;  // against the true masks, when simulated
  std::optional<double> mean_iou_in_container;
  std::string calibration;  // where the registration came from
  std::string region;       // where the container region came from
};

// Where SequenceContext keeps the container it located: cache/located.json, keyed on the first
// depth frame, the cameras, the container's mesh, perception::kLocatorVersion and the libraries
// the locator was built with (delete freely).
std::filesystem::path LocatedCachePath(const std::filesystem::path& sequence);

// One sequence, with its container located once (from the first depth frame), or read from
// LocatedCachePath when nothing it depends on has changed: the same result either way.
class SequenceContext {
 public:
  SequenceContext(const std::filesystem::path& dir, geometry::Container container);

  const dataset::SequenceReader& reader() const { return reader_; }
  const geometry::Container& container() const { return container_; }
  const perception::LocateResult& located() const { return located_; }

  // Writes labels/ from the thermal camera (see decant-cli label). `calibration`: a YAML, or
  // empty for the sequence's own or its cameras' geometry.
  LabelStats WriteThermalLabels(const std::filesystem::path& calibration = {},
                                const perception::ThermalLabelOptions& options = {});
  // The labeller WriteThermalLabels uses (same registration, planes and container region), for
  // relabelling some frames with other options. `region` (optional) says where the region came
  // from.
  perception::ThermalLabeller Labeller(const std::filesystem::path& calibration = {},
                                       const perception::ThermalLabelOptions& options = {},
                                       std::string* region = nullptr) const;
  bool has_labels() const;
  // labels_edited/NNNNNN.png when a person corrected the frame (see dataset::LabelLayer), else
  // labels/NNNNNN.png (CV_8UC1); throws InputError when missing or corrupt.
  cv::Mat Labels(int frame) const;
  // Whether a person corrected the frame's label (labels_edited/).
  bool LabelEdited(int frame) const;
  // The camera that saw the thermal labels, when they were registered from the cameras'
  // geometry (labels/labels.json, or for a live pour's labels the sequence's calibration, says
  // which): the thermal camera and the registration for the labeller's plane. Empty for labels
  // registered by a calibration file, and for a rig without a thermal camera.
  std::optional<estimation::LabelCamera> ThermalLabelCamera() const;

 private:
  dataset::SequenceReader reader_;
  geometry::Container container_;
  perception::LocateResult located_;
};

// The model-based observation of a sequence's labels: a thermal label as the thermal camera saw
// it (estimation::LabelCamera), a person's correction as drawn over the RGB image. Needs the
// container located. It reads `context`'s labels, so `context` must outlive it.
class SequenceObserver {
 public:
  SequenceObserver(const SequenceContext& context, const estimation::VolumeBins& bins,
                   const estimation::ObservationTable& table);
  SequenceObserver(const SequenceObserver&) = delete;
  SequenceObserver& operator=(const SequenceObserver&) = delete;
  // The observer for `frame`'s label.
  const estimation::ModelBasedObserver& For(int frame) const;
  std::vector<double> LogLikelihood(int frame) const;

 private:
  const SequenceContext& context_;
  estimation::ModelBasedObserver rgb_;
  std::optional<estimation::ModelBasedObserver> thermal_;
};

struct GroundTruthOptions {
  estimation::VolumeBins bins{0.0, 400.0, 100};  // finer than the filter's: this is the reference
  estimation::ObservationTable table;
  std::function<void(int, int)> progress;  // (frames observed, frames)
};

struct GroundTruth {
  std::vector<double> viterbi_ml;  // before the scale correction
  std::vector<double> volume_ml;   // after it: the ground-truth volume column
  double slope = 1.0, intercept = 0.0;
  int scale_readings = 0;
  int skipped_frames = 0;
  std::optional<double> rmse_vs_truth_ml;
  nlohmann::json provenance;
};

// Needs labels (writes thermal ones first if there are none). Writes groundtruth.csv
// (index, time_s, viterbi_ml, volume_ml) and groundtruth.json (provenance).
// The correction is fitted to the sequence's own scale readings (with a person's anchors, see
// dataset::EffectiveScaleReadings); CorrectPerContainer refits it
// per container across many sequences, as the paper does.
GroundTruth ComputeGroundTruth(SequenceContext& context, const GroundTruthOptions& options = {});

// One linear correction per container, through the static scale readings of all its sequences,
// applied to each and rewritten into its groundtruth.csv and groundtruth.json.
void CorrectPerContainer(const std::vector<std::pair<const SequenceContext*, GroundTruth*>>& items);

// The online estimators, by the paper's names:
//   model-based-thermal   the model-based HMM on the sequence's thermal (or corrected) labels
//   model-based-detector  the model-based HMM on a colour detector's soft detections
//   model-free            a volume network on the detector's detections (and colour or depth),
//                         through estimation::ModelFreeObserver; needs no container model
struct EstimatorOptions {
  estimation::EstimatorKind kind = estimation::EstimatorKind::kModelBasedThermal;
  std::filesystem::path detector_model;  // the colour detector (the last two), a model directory
  std::filesystem::path volume_model;    // the volume network (model-free), a model directory
  perception::RoiOptions roi;            // where the networks look
  estimation::VolumeBins bins;           // the paper's 0-400 ml in 20
  estimation::ObservationTable table;
  std::optional<std::filesystem::path> transition;  // learned; default when absent
  // The source's outflow prior (stages::StageOptions::outflow); empty: none. A replay takes the
  // volume in the source from the recording's initial_volume_ml.
  std::filesystem::path outflow;
  double outflow_weight = estimation::kDefaultOutflowWeight;
  double likelihood_scale = 1.0;  // stages::StageOptions::likelihood_scale

  // Throws InputError naming the field for options no estimator can run with: the checks a pour
  // makes before it starts (stages::StageOptions::Validate: a network estimator without its
  // detector, a model missing or of another architecture, bins, a transition of other bins), so
  // that a command can refuse them before it reads a sequence.
  void Validate() const;
};

struct EstimateSeries {
  std::vector<double> time_s, median_ml, spread_ml;
  int skipped_frames = 0;
  // Against the ground-truth column (when the sequence has one) and the simulator's truth.
  std::optional<double> rmse_ml, mae_ml, final_error_ml, rmse_vs_truth_ml, final_error_vs_truth_ml;
};

// What an estimator's results are called: the method, or for model-free the volume network's
// directory name ("mf-det").
std::string EstimateName(const EstimatorOptions& options);

// Runs the online filter over the recording as it would have run live; writes
// estimates/<EstimateName>.csv (index, time_s, estimate_ml, spread_ml, skipped).
EstimateSeries RunEstimator(SequenceContext& context, const EstimatorOptions& options = {});

// How the sequence's labels (corrected where a person corrected) fall on the model's expected
// classes (not liquid, edge, liquid; see estimation::ObservationTable) with the liquid at
// `reference_ml` (one per frame: the ground truth, or in simulation the recorded truth), over
// every `every`-th frame: what train-observation fits the table to. Offline, on training pours;
// never at run time. Throws InputError when the container was not located or the sizes differ.
//
// With `detections` (a model's name: detections/<model>/, `decant-cli detect`), that colour
// detector's P(liquid) in RGB pixels is counted instead of the labels, softly: the table the
// model-based estimator reads those detections with (`--method model-based-detector`).
estimation::LabelRates CountLabelRates(SequenceContext& context,
                                       const std::vector<double>& reference_ml, int edge_px,
                                       int every = 3, const std::string& detections = "");

double Rmse(const std::vector<double>& a, const std::vector<double>& b);
double Mae(const std::vector<double>& a, const std::vector<double>& b);

// The paper's plot: estimates against ground truth over a pour, as a PNG.
struct PlotSeries {
  std::string name;
  std::vector<double> values;
  std::array<int, 3> bgr;
};
void WriteVolumePlot(const std::filesystem::path& png, const std::string& title,
                     const std::vector<double>& time_s, const std::vector<PlotSeries>& series);

}  // namespace decant::eval
