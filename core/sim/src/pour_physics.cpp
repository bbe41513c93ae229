#include "decant/sim/pour_physics.h"

#include <algorithm>
#include <cmath>

#include "decant/base/error.h"
#include "decant/geometry/frames.h"

namespace decant::sim {

double WeirFlow(double discharge_coefficient, double width_m, double head_m) {
  if (head_m <= 0.0 || width_m <= 0.0) return 0.0;
  return discharge_coefficient * (2.0 / 3.0) * std::sqrt(2.0 * kGravity) * width_m *
         std::pow(head_m, 1.5);
}

Eigen::Vector3d Parcel::Position(double t) const {
  const double tau = t - emitted_s;
  return p0_W + v0_W * tau + Eigen::Vector3d(0.0, 0.0, -0.5 * kGravity * tau * tau);
}

PourPhysics::PourPhysics(const geometry::Cavity& source, const geometry::Cavity& target,
                         const Eigen::Isometry3d& X_WR, double initial_ml,
                         const PourParameters& parameters)
    : source_(source), target_(target), X_WR_(X_WR), p_(parameters), initial_ml_(initial_ml) {
  if (!(initial_ml >= 0.0 && initial_ml <= source.capacity_ml())) {
    throw InputError("initial volume " + std::to_string(initial_ml) + " ml: expected 0.." +
                     std::to_string(source.capacity_ml()) +
                     " ml, what the source cup holds upright");
  }
  state_.source_ml = initial_ml;
  state_.source_temperature_c = p_.water_temperature_c;
  state_.target_temperature_c = p_.room_temperature_c;

  Eigen::Vector3d centre_R = Eigen::Vector3d::Zero();
  for (const auto& q : target.rim_points())
    centre_R += q;
  centre_R /= static_cast<double>(target.rim_points().size());
  double r = std::numeric_limits<double>::infinity();
  for (const auto& q : target.rim_points())
    r = std::min(r, (q - centre_R).head<2>().norm());
  const Eigen::Vector3d centre_W = X_WR * centre_R;
  opening_centre_W_ = centre_W.head<2>();
  opening_radius_m_ = std::max(0.0, r - 0.002);
  rim_height_W_ = X_WR.translation().z() + target.rim_height_m();

  Eigen::Vector3d source_centre = Eigen::Vector3d::Zero();
  for (const auto& q : source.rim_points())
    source_centre += q;
  source_centre /= static_cast<double>(source.rim_points().size());
  for (const auto& q : source.rim_points())
    source_rim_radius_m_ += (q - source_centre).norm();
  source_rim_radius_m_ /= static_cast<double>(source.rim_points().size());

  // The target's fill table, 1 ml apart (interpolated): the surface height every frame without
  // a bisection every frame.
  const int n = static_cast<int>(std::ceil(target.capacity_ml() / fill_step_ml_));
  std::vector<double> volumes_ml;
  volumes_ml.reserve(n + 1);
  for (int i = 0; i <= n; ++i)
    volumes_ml.push_back(std::min(i * fill_step_ml_, target.capacity_ml()));
  fill_heights_ = target.FillHeightTable(volumes_ml);
}

double PourPhysics::TargetHeightForVolume(double volume_ml) const {
  if (volume_ml <= 0.0) return target_.floor_height_m();
  const double x = volume_ml / fill_step_ml_;
  const int i = std::min(static_cast<int>(x), static_cast<int>(fill_heights_.size()) - 2);
  const double f = std::clamp(x - i, 0.0, 1.0);
  return fill_heights_[i] + f * (fill_heights_[i + 1] - fill_heights_[i]);
}

double PourPhysics::TargetSurfaceHeightW() const {
  if (state_.target_ml <= 0.0) return X_WR_.translation().z();
  return X_WR_.translation().z() + TargetHeightForVolume(state_.target_ml);
}

double PourPhysics::SolveSurfaceOffset(const Eigen::Vector3d& n_S) const {
  double lo = std::numeric_limits<double>::infinity();
  double hi = -lo;
  for (const auto& v : source_.surface().vertices) {
    lo = std::min(lo, n_S.dot(v));
    hi = std::max(hi, n_S.dot(v));
  }
  // The offset where the volume below equals the source's: Illinois false position (the volume
  // is monotone in the offset), a few mesh clips where bisection takes twenty-odd.
  auto excess = [&](double offset) {
    return source_.VolumeBelowMl(geometry::Plane{n_S, offset}) - state_.source_ml;
  };
  if (!(state_.source_ml > 0.0)) return lo;
  double f_lo = -state_.source_ml, f_hi = excess(hi);
  if (!(f_hi > 0.0)) return hi;
  int side = 0;
  double x = 0.5 * (lo + hi);
  for (int i = 0; i < 60 && hi - lo > 1e-8; ++i) {
    x = (lo * f_hi - hi * f_lo) / (f_hi - f_lo);
    if (!(x > lo && x < hi)) x = 0.5 * (lo + hi);
    const double f = excess(x);
    if (std::abs(f) < 1e-6) break;  // a microlitre
    if (f < 0.0) {
      lo = x;
      f_lo = f;
      if (side == -1) f_hi *= 0.5;
      side = -1;
    } else {
      hi = x;
      f_hi = f;
      if (side == 1) f_lo *= 0.5;
      side = 1;
    }
  }
  return x;
}

void PourPhysics::Step(double dt, const Eigen::Isometry3d& X_WS, double tilt_rad) {
  DECANT_DEMAND(dt > 0.0);
  const double t0 = state_.time_s;
  const double t1 = t0 + dt;

  // Slosh: the surface's tilt follows the cup's as a damped oscillator, in fine substeps.
  const double w = 2.0 * M_PI * p_.slosh_frequency_hz;
  const int n_slosh = std::max(1, static_cast<int>(std::ceil(dt / 0.001)));
  const double h = dt / n_slosh;
  for (int i = 0; i < n_slosh; ++i) {
    const double cup = state_.tilt_rad + (tilt_rad - state_.tilt_rad) * (i + 1) / n_slosh;
    const double accel = -w * w * (state_.surface_tilt_rad - cup) -
                         2.0 * p_.slosh_damping_ratio * w * state_.surface_tilt_rate;
    state_.surface_tilt_rate += accel * h;
    state_.surface_tilt_rad += state_.surface_tilt_rate * h;
  }
  state_.tilt_rad = tilt_rad;

  // Outflow over the lip, with the surface as the slosh has it.
  const Eigen::Vector3d n_S = geometry::UpWhenTilted(state_.surface_tilt_rad);
  const geometry::Plane spill = source_.SpillPlane(n_S);
  Eigen::Vector3d lip_S = source_.rim_points().front();
  for (const auto& q : source_.rim_points()) {
    if (n_S.dot(q) < n_S.dot(lip_S)) lip_S = q;
  }
  lip_W_ = X_WS * lip_S;
  double flow_m3_s = 0.0;
  state_.head_m = 0.0;
  if (state_.source_ml > 1e-9) {
    state_.head_m = SolveSurfaceOffset(n_S) - spill.offset;
    if (state_.head_m > 0.0) {
      // The width of lip under the surface: the rim's chord at the depth the head reaches in the
      // rim's plane.
      const double sin_tilt = std::max(std::abs(std::sin(state_.surface_tilt_rad)), 1e-3);
      const double sagitta = std::min(state_.head_m / sin_tilt, source_rim_radius_m_);
      const double chord =
          2.0 * std::sqrt(std::max(0.0, 2.0 * source_rim_radius_m_ * sagitta - sagitta * sagitta));
      flow_m3_s = WeirFlow(p_.discharge_coefficient, chord, state_.head_m);
    }
  }
  const double out_ml = std::min(state_.source_ml, flow_m3_s * geometry::kCubicMetresToMl * dt);
  state_.flow_ml_s = out_ml / dt;
  if (out_ml > 0.0) {
    state_.source_ml -= out_ml;
    state_.in_flight_ml += out_ml;
    Parcel parcel;
    parcel.emitted_s = t1;
    parcel.volume_ml = out_ml;
    parcel.flow_ml_s = state_.flow_ml_s;
    parcel.p0_W = lip_W_;
    // Over the lip, away from the cup: the lip's outward direction, made horizontal.
    const Eigen::Vector3d centre_W = X_WS * Eigen::Vector3d(0, 0, source_.rim_height_m());
    Eigen::Vector3d out = lip_W_ - centre_W;
    out.z() = 0.0;
    if (out.norm() < 1e-9) out = Eigen::Vector3d(0, -1, 0);
    parcel.v0_W = out.normalized() * p_.stream_speed_factor *
                  std::sqrt(2.0 * kGravity * std::max(state_.head_m, 0.0));
    const double drop = lip_W_.z() - rim_height_W_;
    if (drop > 0.0) {
      parcel.crosses_rim_s = t1 + std::sqrt(2.0 * drop / kGravity);
      const Eigen::Vector3d at_rim = parcel.Position(parcel.crosses_rim_s);
      parcel.into_target = (at_rim.head<2>() - opening_centre_W_).norm() < opening_radius_m_;
    } else {
      parcel.crosses_rim_s = t1;  // the lip is below the target's rim: it cannot go in
      parcel.into_target = false;
    }
    const double floor_z = parcel.into_target ? TargetSurfaceHeightW() : 0.0;
    parcel.ends_s = t1 + std::sqrt(2.0 * std::max(lip_W_.z() - floor_z, 0.0) / kGravity);
    parcels_.push_back(parcel);
  }

  // Landing.
  for (auto& parcel : parcels_) {
    if (parcel.landed || parcel.crosses_rim_s > t1) continue;
    parcel.landed = true;
    state_.in_flight_ml -= parcel.volume_ml;
    state_.last_arrival_s = t1;
    if (parcel.into_target) {
      const double room = std::max(0.0, target_.capacity_ml() - state_.target_ml);
      const double in = std::min(parcel.volume_ml, room);
      const double mixed = state_.target_ml + in;
      if (mixed > 0.0) {
        state_.target_temperature_c =
            (state_.target_temperature_c * state_.target_ml + state_.source_temperature_c * in) /
            mixed;
      }
      state_.target_ml = mixed;
      state_.spilled_ml += parcel.volume_ml - in;  // overflow
    } else {
      state_.spilled_ml += parcel.volume_ml;
    }
  }
  while (!parcels_.empty() && parcels_.front().landed && parcels_.front().ends_s <= t1)
    parcels_.pop_front();
  if (parcels_.empty()) state_.in_flight_ml = 0.0;  // no round-off left in the air

  // Cooling, and how high the target's wall has been wetted.
  const double k = dt / p_.cooling_time_constant_s;
  state_.source_temperature_c -= (state_.source_temperature_c - p_.room_temperature_c) * k;
  if (state_.target_ml > 0.0) {
    state_.target_temperature_c -= (state_.target_temperature_c - p_.room_temperature_c) * k;
    state_.wetted_height_m =
        std::max(state_.wetted_height_m, TargetHeightForVolume(state_.target_ml) + 0.003);
  }
  state_.time_s = t1;
}

}  // namespace decant::sim
