// The paper's volume filter: the volume in the target as a histogram over fixed bins, filtered
// forward in log space (prior = transition applied to the last posterior, times the observation
// likelihood, normalised), reported as the posterior median and its spread; and Viterbi decoding
// (max instead of sum, back-tracked from the most probable last state) for offline ground truth.
// Volumes in millilitres.
#pragma once

#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace decant::estimation {

struct VolumeBins {
  double min_ml = 0.0;
  double max_ml = 400.0;
  int count = 20;  // the paper's: 0-400 ml in 20 bins

  void Validate() const;
  double width_ml() const { return (max_ml - min_ml) / count; }
  double centre_ml(int b) const { return min_ml + (b + 0.5) * width_ml(); }
  int BinOf(double volume_ml) const;  // clamped to the range
  bool operator==(const VolumeBins&) const = default;
};

// P(v_t = j | v_{t-1} = i), row-stochastic, with where it came from.
class TransitionModel {
 public:
  // Pouring only adds: stay, or move up one or two bins per frame, with a little mass downward
  // so that an estimate that ran ahead can come back. Used when nothing was learned.
  static TransitionModel Default(const VolumeBins& bins, double frame_rate_hz = 30.0);
  // Counts of bin-to-bin moves between consecutive frames of the given volume series, plus
  // `smoothing` in every cell of a band around the diagonal, row-normalised.
  static TransitionModel Learn(const VolumeBins& bins,
                               const std::vector<std::vector<double>>& series_ml, double smoothing,
                               const std::string& provenance);

  const VolumeBins& bins() const { return bins_; }
  double operator()(int from, int to) const {
    return p_[static_cast<std::size_t>(from) * bins_.count + to];
  }
  const std::string& provenance() const { return provenance_; }

  nlohmann::json ToJson() const;
  static TransitionModel FromJson(const nlohmann::json& j, const std::string& what);
  void Save(const std::filesystem::path& path) const;
  static TransitionModel Load(const std::filesystem::path& path);

 private:
  TransitionModel(VolumeBins bins, std::vector<double> p, std::string provenance);
  VolumeBins bins_;
  std::vector<double> p_;
  std::string provenance_;
};

struct Estimate {
  double median_ml = 0.0;
  double spread_ml = 0.0;  // half the 25-75 % interval
  double mean_ml = 0.0;
  bool valid = false;    // false before any observation, or if the posterior is lost
  bool skipped = false;  // this frame's likelihood was unusable (NaN, all zero, missing)
};

class HistogramFilter {
 public:
  explicit HistogramFilter(TransitionModel transition);
  // Starts from this belief (default: all mass in the lowest bin, an empty target).
  void Reset(std::optional<std::vector<double>> prior = std::nullopt);
  // One frame: `log_likelihood` has one entry per bin (log P(z_t | v_t = b)), or is empty when
  // the frame has no observation. NaN, +inf, or all -inf entries skip the update (flagged), so a
  // bad frame never corrupts the posterior.
  Estimate Update(const std::vector<double>& log_likelihood);
  // The same frame with a drift: `weight` of each bin b's mass is carried up by rise_ml[b] (split
  // between the two bins either side of where it lands; estimation::OutflowPrior's prediction),
  // the rest moves by the transition. Throws InputError for a rise per bin missing or a weight
  // outside [0, 1].
  Estimate Update(const std::vector<double>& log_likelihood, const std::vector<double>& rise_ml,
                  double weight);
  const std::vector<double>& posterior() const { return posterior_; }
  const TransitionModel& transition() const { return transition_; }

 private:
  Estimate Summarise(bool skipped) const;
  std::vector<double> Predict(const std::vector<double>* rise_ml, double weight) const;
  Estimate Correct(std::vector<double> prior, const std::vector<double>& log_likelihood);
  TransitionModel transition_;
  std::vector<double> posterior_;
};

// The continuous median, quartiles and mean of a histogram (mass uniform within each bin).
Estimate Summarise(const VolumeBins& bins, const std::vector<double>& histogram);

struct ViterbiResult {
  std::vector<int> bins;          // the most probable state per frame
  std::vector<double> volume_ml;  // their centres
  int skipped_frames = 0;
};

// Frames with unusable likelihoods contribute nothing (uniform), and are counted.
ViterbiResult Viterbi(const TransitionModel& transition,
                      const std::vector<std::vector<double>>& log_likelihoods,
                      std::optional<std::vector<double>> prior = std::nullopt);

}  // namespace decant::estimation
