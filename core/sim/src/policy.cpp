#include "decant/sim/policy.h"

#include <algorithm>
#include <cmath>

#include "decant/base/error.h"

namespace decant::sim {
namespace {

constexpr double kDeg = M_PI / 180.0;

// Moves the tilt toward `goal` at no more than `rate`, slowing over the last few degrees so
// that the joint's own lag does not make it overshoot.
double Toward(double tilt, double goal, double rate, double /*period*/) {
  constexpr double kGain = 5.0;  // 1/s
  return std::clamp(kGain * (goal - tilt), -rate, rate);
}

class ScriptedPolicy : public Policy {
 public:
  ScriptedPolicy(const geometry::Cavity& source, double initial_ml, double target_ml,
                 double duration_s, std::uint64_t seed)
      : duration_s_(duration_s) {
    std::mt19937_64 rng(seed ^ 0x5C81D7EDULL);
    std::uniform_real_distribution<double> u(0.0, 1.0);
    const double keep = std::clamp(initial_ml - target_ml, 0.0, initial_ml);
    goal_ = keep > 0.0 ? source.LipTiltRad(keep) : 120.0 * kDeg;
    goal_ += (u(rng) - 0.3) * 2.0 * kDeg;
    pre_tilt_ = std::min(kPaperPreTiltRad, goal_);
    pre_rate_ = (25.0 + 20.0 * u(rng)) * kDeg;
    slow_rate_ = (1.5 + 4.5 * u(rng)) * kDeg;
    wobble_hz_ = 0.1 + 0.4 * u(rng);
    wobble_phase_ = 2.0 * M_PI * u(rng);
    upright_at_s_ = duration_s - 2.5 - 1.5 * u(rng);
  }

  double TiltVelocity(const PolicyInput& in) override {
    const double period = 1.0 / 30.0;
    if (in.time_s >= upright_at_s_) return Toward(in.tilt_rad, 0.0, 60.0 * kDeg, period);
    if (in.tilt_rad < pre_tilt_ - 1e-3 && !pre_tilted_)
      return Toward(in.tilt_rad, pre_tilt_, pre_rate_, period);
    pre_tilted_ = true;
    const double rate =
        slow_rate_ * (1.0 + 0.6 * std::sin(2.0 * M_PI * wobble_hz_ * in.time_s + wobble_phase_));
    return Toward(in.tilt_rad, goal_, std::max(rate, 0.2 * kDeg), period);
  }

 private:
  double duration_s_;
  double goal_ = 0.0;
  double pre_tilt_ = 0.0;
  double pre_rate_ = 0.0;
  double slow_rate_ = 0.0;
  double wobble_hz_ = 0.0;
  double wobble_phase_ = 0.0;
  double upright_at_s_ = 0.0;
  bool pre_tilted_ = false;
};

class OraclePolicy : public Policy {
 public:
  OraclePolicy(const geometry::Cavity& source, double initial_ml, double target_ml)
      : target_ml_(target_ml),
        start_(std::min(kPaperPreTiltRad, source.LipTiltRad(initial_ml) - 2.0 * kDeg)) {}

  double TiltVelocity(const PolicyInput& in) override {
    const double period = 1.0 / 30.0;
    DECANT_DEMAND(in.truth != nullptr);
    const double poured = in.truth->target_ml + in.truth->in_flight_ml + in.truth->spilled_ml;
    // Stop early enough that what is still leaving the lip while turning upright makes the
    // difference: about a second of the current flow.
    if (done_ || poured + 0.6 * in.truth->flow_ml_s >= target_ml_) {
      done_ = true;
      return Toward(in.tilt_rad, 0.0, 90.0 * kDeg, period);
    }
    if (in.tilt_rad < start_) return Toward(in.tilt_rad, start_, 40.0 * kDeg, period);
    const double error = target_ml_ - poured;
    // Pour faster while far, gently near the goal.
    const double wanted_flow = std::clamp(0.25 * error, 4.0, 40.0);
    const double rate = (wanted_flow - in.truth->flow_ml_s) * 0.15 * kDeg;
    return std::clamp(rate, -10.0 * kDeg, 8.0 * kDeg);
  }

 private:
  double target_ml_;
  double start_;
  bool done_ = false;
};

}  // namespace

std::unique_ptr<Policy> MakePolicy(const std::string& name, const geometry::Cavity& source,
                                   double initial_ml, double target_ml, double duration_s,
                                   std::uint64_t seed) {
  if (name == "scripted")
    return std::make_unique<ScriptedPolicy>(source, initial_ml, target_ml, duration_s, seed);
  if (name == "oracle") return std::make_unique<OraclePolicy>(source, initial_ml, target_ml);
  throw InputError("policy '" + name + "': expected 'scripted' or 'oracle'");
}

}  // namespace decant::sim
