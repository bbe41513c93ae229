// What the source cup pours, learned from recorded pours: the filter's prior on how fast the
// target fills, from the robot's own wrist rather than from any model of the target.
//
// Liquid leaves a tilted cup over its lip once the cup tilts past the angle at which its surface
// reaches the lip, and the further past, the faster (a weir: the flow grows with the head of
// liquid above the lip). That angle falls as the cup empties. So, with W the wrist angle as the
// robot reports it and S what is still in the source,
//
//   flow(W, S) = gain * max(0, W - (lip_rad + lip_rad_per_100ml * S / 100))^exponent   ml/s,
//
// and what leaves at time t lands in the target lag_s later. The five numbers are fitted to
// recorded pours (their wrist angles, their initial volume and their ground-truth volume in the
// target: `decant-cli train-outflow`), so the source cup, the rig and its wrist's zero are
// whatever the recordings were made with; nothing here reads a mesh or the simulator.
//
// In the filter (OutflowPrior, HistogramFilter::Update with a drift), each bin's volume v is
// carried up by flow(W(t - lag_s), initial - v) * dt per frame, which is what the target would
// gain if it held v now; the observation then corrects it. It needs the volume in the source at
// the start, which the operator gives (`--initial-ml`).
#pragma once

#include <deque>
#include <filesystem>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "decant/estimation/hmm.h"

namespace decant::estimation {

// One recorded pour to fit to: a wrist angle and a reference volume in the target per frame.
struct OutflowSeries {
  double initial_ml = 0.0;  // in the source at the start
  double frame_rate_hz = 30.0;
  std::vector<double> wrist_rad;  // as the robot reported it
  std::vector<double> target_ml;  // the reference (the ground truth), same length
  std::string name;               // for messages
};

struct OutflowModel {
  double lip_rad = 1.5;             // the wrist angle at which an empty source would pour
  double lip_rad_per_100ml = -0.1;  // how that angle moves per 100 ml in the source
  double gain_ml_s = 300.0;         // > 0
  double exponent = 1.5;            // (0, 4]
  double lag_s = 0.3;               // from the lip to the target; [0, 3]
  std::string provenance;
  // Fit quality, per frame against the reference, over the pours it was fitted to.
  double rmse_ml = 0.0;
  int sequences = 0;
  int frames = 0;

  void Validate() const;  // throws InputError naming the field
  // ml/s over the lip at wrist angle `wrist_rad` with `source_ml` in the source.
  double FlowMlS(double wrist_rad, double source_ml) const;
  // The target's volume over a recorded pour as the model alone would have it: the wrist's
  // series integrated from `initial_ml`, delayed by lag_s.
  std::vector<double> Predict(double initial_ml, double frame_rate_hz,
                              const std::vector<double>& wrist_rad) const;

  nlohmann::json ToJson() const;
  static OutflowModel FromJson(const nlohmann::json& j, const std::string& what);
  void Save(const std::filesystem::path& path) const;
  static OutflowModel Load(const std::filesystem::path& path);  // throws InputError naming it
};

// Least squares over every third frame of every pour (Levenberg-Marquardt from a few starts),
// the residual the model's prediction against the reference. Throws InputError for no pours, a
// pour whose series differ in length, or pours in which nothing was poured.
OutflowModel FitOutflow(const std::vector<OutflowSeries>& pours, const std::string& provenance);

// The model at run time, one frame at a time: it keeps the wrist's recent angles for the lag.
class OutflowPrior {
 public:
  // `weight` of the mass follows the model each frame, the rest the filter's own transition
  // (so a wrong initial volume, or another cup, is left to the observation to correct); (0, 1].
  // At 1 the model alone moves the mass, which then never goes down: an ablation, not a setting.
  OutflowPrior(OutflowModel model, double initial_ml, double frame_rate_hz, double weight);
  // The rise (ml) each bin's volume would see this frame, for HistogramFilter::Update: frames are
  // taken as 1 / frame_rate_hz apart, as Predict takes a recording's.
  std::vector<double> Step(double wrist_rad, const VolumeBins& bins);
  double weight() const { return weight_; }
  const OutflowModel& model() const { return model_; }

 private:
  OutflowModel model_;
  double initial_ml_;
  double dt_s_;
  double weight_;
  std::deque<double> wrist_;  // the last lag's worth of angles, newest last
};

// The shipped prior's weight: how much of the mass follows the model each frame.
inline constexpr double kDefaultOutflowWeight = 0.9;
// What the observation's log-likelihood is scaled by beside an outflow prior
// (stages::StageOptions::likelihood_scale).
inline constexpr double kOutflowLikelihoodScale = 0.2;

}  // namespace decant::estimation
