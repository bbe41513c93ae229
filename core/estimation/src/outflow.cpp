#include "decant/estimation/outflow.h"

#include <algorithm>
#include <cmath>

#include <Eigen/Core>
#include <unsupported/Eigen/NonLinearOptimization>
#include <unsupported/Eigen/NumericalDiff>

#include "decant/base/error.h"
#include "decant/base/json_fields.h"
#include "decant/base/json_file.h"

namespace decant::estimation {
namespace {

void Require(bool ok, const std::string& field, double value, const std::string& expected) {
  if (!ok) {
    throw InputError("outflow model: " + field + " = " + std::to_string(value) + ": expected " +
                     expected);
  }
}

constexpr int kEvery = 3;  // frames between the residuals of a fit

// A series at a fractional index `at` (>= 0), between the two frames either side; the last one
// past the end. What lands lag_s after it left the lip: Predict's volumes and the prior's angles.
template <typename Series>
double Between(const Series& v, double at) {
  const auto i = static_cast<std::size_t>(at);
  const double f = at - static_cast<double>(i);
  return i + 1 < v.size() ? v[i] * (1.0 - f) + v[i + 1] * f : v[i];
}

// The model from the fit's unknowns: the gain through exp so that it stays positive, the others
// clamped to their valid ranges.
OutflowModel FromUnknowns(const Eigen::VectorXd& x) {
  OutflowModel m;
  m.lip_rad = x[0];
  m.lip_rad_per_100ml = x[1];
  m.gain_ml_s = std::exp(std::clamp(x[2], -10.0, 12.0));
  m.exponent = std::clamp(x[3], 0.1, 4.0);
  m.lag_s = std::clamp(x[4], 0.0, 3.0);
  return m;
}

struct FitResiduals {
  using Scalar = double;
  using InputType = Eigen::VectorXd;
  using ValueType = Eigen::VectorXd;
  using JacobianType = Eigen::MatrixXd;
  enum { InputsAtCompileTime = Eigen::Dynamic, ValuesAtCompileTime = Eigen::Dynamic };

  const std::vector<OutflowSeries>* pours;
  int count;
  int inputs() const { return 5; }
  int values() const { return count; }
  int operator()(const Eigen::VectorXd& x, Eigen::VectorXd& r) const {
    const OutflowModel m = FromUnknowns(x);
    int k = 0;
    for (const OutflowSeries& p : *pours) {
      const std::vector<double> predicted = m.Predict(p.initial_ml, p.frame_rate_hz, p.wrist_rad);
      for (std::size_t t = 0; t < predicted.size(); t += kEvery)
        r[k++] = predicted[t] - p.target_ml[t];
    }
    return 0;
  }
};

double Rms(const Eigen::VectorXd& r) {
  return r.size() == 0 ? 0.0 : std::sqrt(r.squaredNorm() / static_cast<double>(r.size()));
}

}  // namespace

void OutflowModel::Validate() const {
  Require(std::isfinite(lip_rad) && std::abs(lip_rad) <= 10.0, "lip_rad", lip_rad, "[-10, 10]");
  Require(std::isfinite(lip_rad_per_100ml) && std::abs(lip_rad_per_100ml) <= 10.0,
          "lip_rad_per_100ml", lip_rad_per_100ml, "[-10, 10]");
  Require(std::isfinite(gain_ml_s) && gain_ml_s > 0.0 && gain_ml_s < 1e6, "gain_ml_s", gain_ml_s,
          "(0, 1e6)");
  Require(exponent > 0.0 && exponent <= 4.0, "exponent", exponent, "(0, 4]");
  Require(lag_s >= 0.0 && lag_s <= 3.0, "lag_s", lag_s, "[0, 3]");
}

double OutflowModel::FlowMlS(double wrist_rad, double source_ml) const {
  if (!(source_ml > 0.0) || !std::isfinite(wrist_rad)) return 0.0;
  const double head = wrist_rad - (lip_rad + lip_rad_per_100ml * source_ml / 100.0);
  return head > 0.0 ? gain_ml_s * std::pow(head, exponent) : 0.0;
}

std::vector<double> OutflowModel::Predict(double initial_ml, double frame_rate_hz,
                                          const std::vector<double>& wrist_rad) const {
  const double dt = 1.0 / frame_rate_hz;
  std::vector<double> poured(wrist_rad.size());
  double source = initial_ml;
  for (std::size_t t = 0; t < wrist_rad.size(); ++t) {
    source -= std::min(FlowMlS(wrist_rad[t], source) * dt, std::max(source, 0.0));
    poured[t] = initial_ml - source;
  }
  // What reached the target by frame t left the lip by t - lag (between two frames: interpolated).
  const double lag_frames = lag_s * frame_rate_hz;
  std::vector<double> target(poured.size(), 0.0);
  for (std::size_t t = 0; t < poured.size(); ++t) {
    const double at = static_cast<double>(t) - lag_frames;
    if (at < 0.0) continue;
    target[t] = Between(poured, at);
  }
  return target;
}

nlohmann::json OutflowModel::ToJson() const {
  return {{"format", "decant-outflow"},
          {"format_version", 1},
          {"lip_rad", lip_rad},
          {"lip_rad_per_100ml", lip_rad_per_100ml},
          {"gain_ml_s", gain_ml_s},
          {"exponent", exponent},
          {"lag_s", lag_s},
          {"provenance", provenance},
          {"fit", {{"rmse_ml", rmse_ml}, {"sequences", sequences}, {"frames", frames}}}};
}

OutflowModel OutflowModel::FromJson(const nlohmann::json& j, const std::string& what) {
  const JsonFields f(j, what);
  if (f.String("format", "") != "decant-outflow") f.Fail("format", "\"decant-outflow\"");
  if (const int v = f.Integer("format_version"); v != 1)
    f.Fail("format_version",
           "1 (this build reads version 1; the file is version " + std::to_string(v) + ")");
  OutflowModel m;
  m.lip_rad = f.Number("lip_rad");
  m.lip_rad_per_100ml = f.Number("lip_rad_per_100ml");
  m.gain_ml_s = f.Number("gain_ml_s");
  m.exponent = f.Number("exponent");
  m.lag_s = f.Number("lag_s");
  m.provenance = f.String("provenance", "");
  if (f.Has("fit")) {
    const JsonFields fit = f.Object("fit");
    m.rmse_ml = fit.Number("rmse_ml", 0.0);
    m.sequences = fit.Integer("sequences", 0);
    m.frames = fit.Integer("frames", 0);
  }
  try {
    m.Validate();
  } catch (const InputError& e) {
    throw InputError(what + ": " + e.what());
  }
  return m;
}

void OutflowModel::Save(const std::filesystem::path& path) const {
  WriteJsonFile(path, ToJson());
}

OutflowModel OutflowModel::Load(const std::filesystem::path& path) {
  return FromJson(ReadJsonFile(path, "outflow model"), "outflow model '" + path.string() + "'");
}

OutflowModel FitOutflow(const std::vector<OutflowSeries>& pours, const std::string& provenance) {
  if (pours.empty()) throw InputError("outflow fit: no pours to fit to");
  int count = 0, frames = 0;
  bool poured = false;
  for (const OutflowSeries& p : pours) {
    if (p.wrist_rad.size() != p.target_ml.size())
      throw InputError("outflow fit: " + p.name + ": " + std::to_string(p.wrist_rad.size()) +
                       " wrist angles but " + std::to_string(p.target_ml.size()) + " volumes");
    if (!(p.initial_ml > 0.0) || !(p.frame_rate_hz > 0.0))
      throw InputError("outflow fit: " + p.name + ": no initial volume or frame rate");
    for (double v : p.target_ml) {
      if (!std::isfinite(v)) throw InputError("outflow fit: " + p.name + ": a volume not finite");
      poured |= v > 1.0;
    }
    count += static_cast<int>((p.target_ml.size() + kEvery - 1) / kEvery);
    frames += static_cast<int>(p.target_ml.size());
  }
  if (!poured) throw InputError("outflow fit: nothing was poured in any of the pours");
  FitResiduals residuals{&pours, count};
  Eigen::NumericalDiff<FitResiduals> numeric(residuals);
  // A few starts across the plausible lip angles: the hinge at the lip makes the fit local.
  Eigen::VectorXd best;
  double best_rms = std::numeric_limits<double>::infinity();
  Eigen::VectorXd r(count);
  for (double lip : {1.4, 1.7, 2.0}) {
    Eigen::VectorXd x(5);
    x << lip, -0.1, std::log(300.0), 1.0, 0.3;
    Eigen::LevenbergMarquardt<Eigen::NumericalDiff<FitResiduals>> lm(numeric);
    lm.parameters.maxfev = 400;
    lm.minimize(x);
    residuals(x, r);
    if (Rms(r) < best_rms) {
      best_rms = Rms(r);
      best = x;
    }
  }
  OutflowModel m = FromUnknowns(best);
  m.provenance = provenance;
  m.rmse_ml = best_rms;
  m.sequences = static_cast<int>(pours.size());
  m.frames = frames;
  try {
    m.Validate();
  } catch (const InputError& e) {
    throw InputError(std::string("outflow fit: did not converge to a usable model (") + e.what() +
                     "); are these pours of one cup, with their wrist angles?");
  }
  return m;
}

OutflowPrior::OutflowPrior(OutflowModel model, double initial_ml, double frame_rate_hz,
                           double weight)
    : model_(std::move(model)),
      initial_ml_(initial_ml),
      dt_s_(1.0 / frame_rate_hz),
      weight_(weight) {
  model_.Validate();
  if (!(initial_ml > 0.0 && std::isfinite(initial_ml)))
    throw InputError("outflow prior: the volume in the source at the start (" +
                     std::to_string(initial_ml) + " ml) must be given and positive");
  if (!(frame_rate_hz > 0.0)) throw InputError("outflow prior: frame rate must be positive");
  if (!(weight > 0.0 && weight <= 1.0))
    throw InputError("outflow prior: weight = " + std::to_string(weight) + ": expected (0, 1]");
}

std::vector<double> OutflowPrior::Step(double wrist_rad, const VolumeBins& bins) {
  // As Predict has it: what lands now left the lip lag_s ago (between the two frames either side),
  // nothing before the first frame, and nothing from a frame without a wrist reading (NaN).
  wrist_.push_back(wrist_rad);
  const double lag_frames = model_.lag_s / dt_s_;
  while (static_cast<double>(wrist_.size()) > std::ceil(lag_frames) + 1.0)
    wrist_.pop_front();
  std::vector<double> rise(static_cast<std::size_t>(bins.count), 0.0);
  const double at = static_cast<double>(wrist_.size() - 1) - lag_frames;
  if (at < 0.0) return rise;
  const double w = Between(wrist_, at);
  for (int b = 0; b < bins.count; ++b) {
    const double source = initial_ml_ - bins.centre_ml(b);
    rise[b] = std::min(model_.FlowMlS(w, source) * dt_s_, std::max(source, 0.0));
  }
  return rise;
}

}  // namespace decant::estimation
