#include "decant/estimation/hmm.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "decant/base/error.h"
#include "decant/base/json_fields.h"
#include "decant/base/json_file.h"

namespace decant::estimation {
namespace {

constexpr double kNegInf = -std::numeric_limits<double>::infinity();

bool Usable(const std::vector<double>& ll, int bins) {
  if (static_cast<int>(ll.size()) != bins) return false;
  bool any = false;
  for (double v : ll) {
    if (std::isnan(v) || v == std::numeric_limits<double>::infinity()) return false;
    any |= v > kNegInf;
  }
  return any;
}

std::vector<double> EmptyTarget(const VolumeBins& bins) {
  std::vector<double> p(bins.count, 0.0);
  p[bins.BinOf(0.0)] = 1.0;
  return p;
}

}  // namespace

void VolumeBins::Validate() const {
  if (!(std::isfinite(min_ml) && std::isfinite(max_ml) && max_ml > min_ml)) {
    throw InputError("volume bins: range [" + std::to_string(min_ml) + ", " +
                     std::to_string(max_ml) + "] ml: expected min < max");
  }
  if (count < 2 || count > 2000)
    throw InputError("volume bins: count = " + std::to_string(count) + ": expected 2..2000");
}

int VolumeBins::BinOf(double v) const {
  const int b = static_cast<int>(std::floor((v - min_ml) / width_ml()));
  return std::clamp(b, 0, count - 1);
}

TransitionModel::TransitionModel(VolumeBins bins, std::vector<double> p, std::string provenance)
    : bins_(bins), p_(std::move(p)), provenance_(std::move(provenance)) {}

TransitionModel TransitionModel::Default(const VolumeBins& bins, double frame_rate_hz) {
  bins.Validate();
  // A pour adds up to about 40 ml/s; per frame that is this many bins at most.
  const double per_frame_bins = 40.0 / frame_rate_hz / bins.width_ml();
  const int reach = std::max(1, static_cast<int>(std::ceil(2.0 * per_frame_bins)));
  const double up = std::min(0.3, 0.5 * per_frame_bins + 0.02);
  std::vector<double> p(static_cast<std::size_t>(bins.count) * bins.count, 0.0);
  for (int i = 0; i < bins.count; ++i) {
    double* row = &p[static_cast<std::size_t>(i) * bins.count];
    row[i] = 1.0;
    for (int k = 1; k <= reach && i + k < bins.count; ++k)
      row[i + k] = up / k;
    if (i > 0) row[i - 1] = 0.01;
    double sum = 0.0;
    for (int j = 0; j < bins.count; ++j)
      sum += row[j];
    for (int j = 0; j < bins.count; ++j)
      row[j] /= sum;
  }
  return TransitionModel(bins, std::move(p),
                         "default: stay, or up to " + std::to_string(reach) + " bins up per frame");
}

TransitionModel TransitionModel::Learn(const VolumeBins& bins,
                                       const std::vector<std::vector<double>>& series,
                                       double smoothing, const std::string& provenance) {
  bins.Validate();
  if (!(smoothing > 0.0))
    throw InputError("transition smoothing = " + std::to_string(smoothing) + ": expected > 0");
  std::vector<double> counts(static_cast<std::size_t>(bins.count) * bins.count, 0.0);
  std::size_t moves = 0;
  for (const auto& s : series) {
    for (std::size_t t = 1; t < s.size(); ++t) {
      counts[static_cast<std::size_t>(bins.BinOf(s[t - 1])) * bins.count + bins.BinOf(s[t])] += 1.0;
      ++moves;
    }
  }
  if (moves == 0) throw InputError("transition: no volume series to learn from");
  // Smoothing in a band (two bins down to four up): unseen but plausible moves keep some mass,
  // impossible ones (a jump across the container) none.
  for (int i = 0; i < bins.count; ++i) {
    double* row = &counts[static_cast<std::size_t>(i) * bins.count];
    for (int j = std::max(0, i - 2); j <= std::min(bins.count - 1, i + 4); ++j)
      row[j] += smoothing;
    double sum = 0.0;
    for (int j = 0; j < bins.count; ++j)
      sum += row[j];
    for (int j = 0; j < bins.count; ++j)
      row[j] /= sum;
  }
  return TransitionModel(bins, std::move(counts),
                         provenance + " (" + std::to_string(moves) + " frame moves, smoothing " +
                             std::to_string(smoothing) + ")");
}

nlohmann::json TransitionModel::ToJson() const {
  return {{"format_version", 1},
          {"bins", {{"min_ml", bins_.min_ml}, {"max_ml", bins_.max_ml}, {"count", bins_.count}}},
          {"provenance", provenance_},
          {"p", p_}};
}

TransitionModel TransitionModel::FromJson(const nlohmann::json& j, const std::string& what) {
  const JsonFields f(j, what);
  const JsonFields b = f.Object("bins");
  VolumeBins bins{b.Number("min_ml"), b.Number("max_ml"), b.Integer("count")};
  try {
    bins.Validate();
  } catch (const InputError& e) {
    throw InputError(what + ": " + e.what());
  }
  const auto& p = f.Raw("p");
  if (!p.is_array() || p.size() != static_cast<std::size_t>(bins.count) * bins.count) {
    f.Fail("p", "an array of count x count probabilities");
  }
  std::vector<double> values;
  for (const auto& v : p) {
    if (!v.is_number() || v.get<double>() < 0.0) f.Fail("p", "non-negative numbers");
    values.push_back(v.get<double>());
  }
  for (int i = 0; i < bins.count; ++i) {
    double sum = 0.0;
    for (int k = 0; k < bins.count; ++k)
      sum += values[static_cast<std::size_t>(i) * bins.count + k];
    if (std::abs(sum - 1.0) > 1e-6)
      f.Fail("p", "rows that sum to 1 (row " + std::to_string(i) + " sums to " +
                      std::to_string(sum) + ")");
  }
  return TransitionModel(bins, std::move(values), f.String("provenance", ""));
}

void TransitionModel::Save(const std::filesystem::path& path) const {
  WriteJsonFile(path, ToJson());
}

TransitionModel TransitionModel::Load(const std::filesystem::path& path) {
  return FromJson(ReadJsonFile(path, "transition"), "transition '" + path.string() + "'");
}

Estimate Summarise(const VolumeBins& bins, const std::vector<double>& h) {
  Estimate e;
  double total = 0.0;
  for (double v : h)
    total += v;
  if (!(total > 0.0) || !std::isfinite(total)) return e;
  auto quantile = [&](double q) {
    double acc = 0.0;
    for (int b = 0; b < bins.count; ++b) {
      const double m = h[b] / total;
      if (acc + m >= q && m > 0.0) return bins.min_ml + (b + (q - acc) / m) * bins.width_ml();
      acc += m;
    }
    return bins.max_ml;
  };
  e.median_ml = quantile(0.5);
  e.spread_ml = 0.5 * (quantile(0.75) - quantile(0.25));
  for (int b = 0; b < bins.count; ++b)
    e.mean_ml += h[b] / total * bins.centre_ml(b);
  e.valid = true;
  return e;
}

HistogramFilter::HistogramFilter(TransitionModel transition) : transition_(std::move(transition)) {
  Reset();
}

void HistogramFilter::Reset(std::optional<std::vector<double>> prior) {
  const int n = transition_.bins().count;
  if (prior) {
    if (static_cast<int>(prior->size()) != n)
      throw InputError("filter prior: expected one value per bin");
    posterior_ = *prior;
    double sum = 0.0;
    for (double v : posterior_)
      sum += v;
    if (!(sum > 0.0)) throw InputError("filter prior: expected positive mass");
    for (double& v : posterior_)
      v /= sum;
  } else {
    posterior_ = EmptyTarget(transition_.bins());
  }
}

Estimate HistogramFilter::Update(const std::vector<double>& ll) {
  return Correct(Predict(nullptr, 0.0), ll);
}

Estimate HistogramFilter::Update(const std::vector<double>& ll, const std::vector<double>& rise_ml,
                                 double weight) {
  if (static_cast<int>(rise_ml.size()) != transition_.bins().count)
    throw InputError("filter drift: expected one rise per bin");
  if (!(weight >= 0.0 && weight <= 1.0))
    throw InputError("filter drift: weight = " + std::to_string(weight) + ": expected 0..1");
  return Correct(Predict(&rise_ml, weight), ll);
}

std::vector<double> HistogramFilter::Predict(const std::vector<double>* rise_ml,
                                             double weight) const {
  const VolumeBins& bins = transition_.bins();
  const int n = bins.count;
  const double keep = rise_ml ? 1.0 - weight : 1.0;
  // The transition applied to the last posterior.
  std::vector<double> prior(n, 0.0);
  for (int i = 0; i < n; ++i) {
    if (posterior_[i] == 0.0) continue;
    const double mass = posterior_[i];
    if (keep > 0.0) {
      for (int j = 0; j < n; ++j)
        prior[j] += keep * transition_(i, j) * mass;
    }
    if (!rise_ml || weight == 0.0) continue;
    // The drift: this bin's mass carried up by its rise, split between the two bins either side
    // of where it lands (a rise of a third of a bin moves a third of the mass one bin up).
    // A NaN or negative rise stays; one past the top (or +inf) lands in the top bin.
    const double r = (*rise_ml)[i];
    const double rise_bins = r > 0.0 ? r / bins.width_ml() : 0.0;
    const double to = std::min(i + rise_bins, static_cast<double>(n - 1));
    const int low = static_cast<int>(std::floor(to));
    const double up = low == n - 1 ? 0.0 : to - low;
    prior[low] += weight * mass * (1.0 - up);
    if (up > 0.0) prior[low + 1] += weight * mass * up;
  }
  return prior;
}

Estimate HistogramFilter::Correct(std::vector<double> prior, const std::vector<double>& ll) {
  const int n = transition_.bins().count;
  if (!Usable(ll, n)) {
    posterior_ = prior;
    return Summarise(true);
  }
  // Correct, in log space: the likelihoods of thousands of pixels underflow any double.
  double best = kNegInf;
  std::vector<double> log_post(n);
  for (int j = 0; j < n; ++j) {
    log_post[j] = prior[j] > 0.0 ? std::log(prior[j]) + ll[j] : kNegInf;
    best = std::max(best, log_post[j]);
  }
  if (best == kNegInf) {  // the observation contradicts every state the prior allows
    posterior_ = prior;
    return Summarise(true);
  }
  double sum = 0.0;
  for (int j = 0; j < n; ++j) {
    posterior_[j] = std::exp(log_post[j] - best);
    sum += posterior_[j];
  }
  for (double& v : posterior_)
    v /= sum;
  return Summarise(false);
}

Estimate HistogramFilter::Summarise(bool skipped) const {
  Estimate e = estimation::Summarise(transition_.bins(), posterior_);
  e.skipped = skipped;
  return e;
}

ViterbiResult Viterbi(const TransitionModel& transition,
                      const std::vector<std::vector<double>>& lls,
                      std::optional<std::vector<double>> prior) {
  const int n = transition.bins().count;
  const std::size_t T = lls.size();
  ViterbiResult r;
  if (T == 0) return r;
  std::vector<double> log_t(static_cast<std::size_t>(n) * n);
  for (int i = 0; i < n; ++i) {
    for (int j = 0; j < n; ++j)
      log_t[static_cast<std::size_t>(i) * n + j] =
          transition(i, j) > 0.0 ? std::log(transition(i, j)) : kNegInf;
  }
  const std::vector<double> p0 = prior ? *prior : EmptyTarget(transition.bins());
  std::vector<double> delta(n), next(n);
  std::vector<int> back(T * n, 0);
  auto observation = [&](std::size_t t, int j) {
    if (!Usable(lls[t], n)) return 0.0;
    return lls[t][j];
  };
  for (std::size_t t = 0; t < T; ++t) {
    if (!Usable(lls[t], n)) ++r.skipped_frames;
  }
  // The first frame follows the prior through one transition, like the filter.
  for (int j = 0; j < n; ++j) {
    double best = kNegInf;
    int arg = 0;
    for (int i = 0; i < n; ++i) {
      const double v =
          (p0[i] > 0.0 ? std::log(p0[i]) : kNegInf) + log_t[static_cast<std::size_t>(i) * n + j];
      if (v > best) {
        best = v;
        arg = i;
      }
    }
    delta[j] = best + observation(0, j);
    back[j] = arg;
  }
  for (std::size_t t = 1; t < T; ++t) {
    for (int j = 0; j < n; ++j) {
      double best = kNegInf;
      int arg = 0;
      for (int i = 0; i < n; ++i) {
        const double v = delta[i] + log_t[static_cast<std::size_t>(i) * n + j];
        if (v > best) {
          best = v;
          arg = i;
        }
      }
      next[j] = best + observation(t, j);
      back[t * n + j] = arg;
    }
    // Keep the numbers in range.
    const double top = *std::max_element(next.begin(), next.end());
    for (int j = 0; j < n; ++j)
      delta[j] = std::isfinite(top) ? next[j] - top : next[j];
  }
  r.bins.assign(T, 0);
  r.bins[T - 1] = static_cast<int>(std::max_element(delta.begin(), delta.end()) - delta.begin());
  for (std::size_t t = T - 1; t > 0; --t)
    r.bins[t - 1] = back[t * n + r.bins[t]];
  for (int b : r.bins)
    r.volume_ml.push_back(transition.bins().centre_ml(b));
  return r;
}

}  // namespace decant::estimation
