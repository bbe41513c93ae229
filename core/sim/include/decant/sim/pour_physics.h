// Liquid physics of a pour, from fluid mechanics rather than scripted curves.
//
// - The source's free surface is the plane, normal to the (sloshing) surface normal, below which
//   the cup's cavity holds exactly the liquid left (Cavity::VolumeBelowMl, bisection).
// - Outflow over the lip follows the weir law Q = Cd (2/3) sqrt(2 g) b h^(3/2), with h the head
//   of the surface above the lowest rim point and b the width of the lip the surface covers
//   (the rim's chord at that depth, so b itself grows with h).
// - Liquid leaves the lip as parcels at speed k sqrt(2 g h) along the pour direction and falls
//   ballistically; a parcel that crosses the target's rim plane inside its opening goes in, any
//   other spills, and so does whatever overflows the target.
// - The surface lags the cup: its tilt psi follows the cup's tilt theta as a damped oscillator
//   (the first sloshing mode), so fast wrist moves overshoot.
// - Temperatures: the water cools toward the room (Newton); what lands mixes with what is there.
//
// Volumes are conserved exactly: source + in flight + target + spilled = initial at every step.
#pragma once

#include <deque>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "decant/geometry/cavity.h"

namespace decant::sim {

inline constexpr double kGravity = 9.81;

// The weir law: flow in m^3/s over a lip of width b (m) with head h (m).
double WeirFlow(double discharge_coefficient, double width_m, double head_m);

struct PourParameters {
  double discharge_coefficient = 0.62;
  double slosh_frequency_hz = 3.0;
  double slosh_damping_ratio = 0.08;
  double stream_speed_factor = 0.9;
  double water_temperature_c = 93.0;
  double room_temperature_c = 22.0;
  double cooling_time_constant_s = 1800.0;
};

struct PourState {
  double time_s = 0.0;
  double source_ml = 0.0;
  double in_flight_ml = 0.0;
  double target_ml = 0.0;
  double spilled_ml = 0.0;
  double tilt_rad = 0.0;          // the cup's
  double surface_tilt_rad = 0.0;  // the source surface's (sloshing)
  double surface_tilt_rate = 0.0;
  double head_m = 0.0;  // above the lip; <= 0 when not pouring
  double flow_ml_s = 0.0;
  double source_temperature_c = 93.0;
  double target_temperature_c = 22.0;
  double wetted_height_m = 0.0;  // highest the target's liquid has reached, frame R
  double last_arrival_s = -1e9;  // when liquid last landed anywhere
};

// A bit of liquid in the air. Its position at time t is p0 + v0 (t - t0) + g (t - t0)^2 / 2.
struct Parcel {
  double emitted_s = 0.0;
  double volume_ml = 0.0;
  double flow_ml_s = 0.0;  // the flow it left with, for the stream's thickness
  Eigen::Vector3d p0_W = Eigen::Vector3d::Zero();
  Eigen::Vector3d v0_W = Eigen::Vector3d::Zero();
  double crosses_rim_s = 0.0;  // when it reaches the target's rim plane
  bool into_target = false;
  bool landed = false;  // counted in the target or spilled
  double ends_s = 0.0;  // when it reaches the liquid surface or the table (for drawing)

  Eigen::Vector3d Position(double t) const;
};

class PourPhysics {
 public:
  // `source` and `target` are cavities in their own frames; X_WR places the target.
  PourPhysics(const geometry::Cavity& source, const geometry::Cavity& target,
              const Eigen::Isometry3d& X_WR, double initial_ml, const PourParameters& parameters);

  // Advances by dt with the cup at pose X_WS and tilt theta (both at the end of the step).
  void Step(double dt, const Eigen::Isometry3d& X_WS, double tilt_rad);

  const PourState& state() const { return state_; }
  const std::deque<Parcel>& parcels() const { return parcels_; }
  double initial_ml() const { return initial_ml_; }
  // World height of the target's liquid surface (the table's height if it is empty).
  double TargetSurfaceHeightW() const;
  // Height of the target's surface in its own frame for a volume (interpolated fill table).
  double TargetHeightForVolume(double volume_ml) const;
  // Where the source's liquid surface meets the lip, in W (the stream's origin), and the
  // horizontal pour direction.
  Eigen::Vector3d lip_W() const { return lip_W_; }

 private:
  double SolveSurfaceOffset(const Eigen::Vector3d& n_S) const;

  const geometry::Cavity& source_;
  const geometry::Cavity& target_;
  Eigen::Isometry3d X_WR_;
  PourParameters p_;
  double initial_ml_;
  PourState state_;
  std::deque<Parcel> parcels_;
  Eigen::Vector3d lip_W_ = Eigen::Vector3d::Zero();
  // Target opening, in W: centre and the radius a parcel must land within.
  Eigen::Vector2d opening_centre_W_;
  double opening_radius_m_ = 0.0;
  double rim_height_W_ = 0.0;
  double source_rim_radius_m_ = 0.0;
  std::vector<double> fill_heights_;  // target: height at volume i * fill_step_ml_
  double fill_step_ml_ = 1.0;
};

}  // namespace decant::sim
