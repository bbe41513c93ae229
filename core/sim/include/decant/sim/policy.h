// Wrist policies for recording simulated data (not the pour controller; that lives in
// core/control and sees only estimates).
//
// scripted: pre-tilts to 75 degrees, then tilts on a randomised profile toward the tilt at which
//           the source would hold (initial - target) at rest, holds, and turns upright in time.
//           Open loop: it knows the source's geometry and the initial volume, not the poured
//           amount.
// oracle:   pre-tilts, then pours on the true poured volume (target plus in flight) and turns
//           upright when the target is met. For data collection only.
#pragma once

#include <cstdint>
#include <memory>
#include <random>
#include <string>

#include "decant/geometry/cavity.h"
#include "decant/sim/pour_physics.h"

namespace decant::sim {

struct PolicyInput {
  double time_s = 0.0;
  double tilt_rad = 0.0;
  const PourState* truth = nullptr;  // only the oracle looks
};

class Policy {
 public:
  virtual ~Policy() = default;
  // Wrist velocity command for the next frame period, rad/s.
  virtual double TiltVelocity(const PolicyInput& input) = 0;
};

inline constexpr double kPaperPreTiltRad = 75.0 * M_PI / 180.0;

// "scripted" or "oracle"; throws InputError otherwise.
std::unique_ptr<Policy> MakePolicy(const std::string& name, const geometry::Cavity& source,
                                   double initial_ml, double target_ml, double duration_s,
                                   std::uint64_t seed);

}  // namespace decant::sim
