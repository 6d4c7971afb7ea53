// The Localiser's Kalman method (localise.method "kalman", docs/localisation.md, "The Kalman
// filter"): the pose estimator's horizontal error is one state, a first-order Gauss–Markov
// process per axis (the same prior the particles follow), corrected ping by ping by the range
// of the ping's first return against the range the one map expects at the corrected pose. The
// map holds every ping at the offset it corrected; one particle carries the offset and that
// map, so the filter's interface (the estimate, the best particle's map) is unchanged.
//
// The measurement is linearised about the corrected pose: H, the change of the expected range
// per metre of offset, is measured in the map by marching again with the beam moved
// lateral_step_m to either side, across the beam and along it (horizontally). For a wall met at
// incidence ψ, the range changes by −1 a metre along the beam and by tan ψ across it: a ping
// constrains the position along the wall's normal. For the floor or the roof, met by the fan's
// edge, moving along the beam changes the range by nothing, so neither is assumed. Heading and
// depth are not corrected: the compass and the depth gauge are
// better than a range can tell them.

#include <algorithm>
#include <cmath>

#include "cavemap/mapping/localise/localiser.hpp"
#include "cavemap/mapping/vec3.hpp"

namespace cavemap::mapping::localise {

void Localiser::kalman_predict(const pose::RovState& s) {
  const double dt = std::max<double>(0.0, static_cast<double>(s.t_ns - last_t_ns_) * 1e-9);
  last_t_ns_ = std::max(last_t_ns_, s.t_ns);
  if (dt <= 0.0) return;
  const double a = std::exp(-dt / config_.horizontal_tau_s);
  const double sigma = prior_sigmas(s).horizontal_m;
  PoseOffset& offset = particles_.empty() ? fallback_ : particles_[0].offset;
  offset.shift = {offset.shift.x * a, offset.shift.y * a, 0.0};
  if (!particles_.empty()) fallback_ = offset;
  kalman_pxx_ = a * a * kalman_pxx_ + (1.0 - a * a) * sigma * sigma;
  kalman_pxy_ = a * a * kalman_pxy_;
  kalman_pyy_ = a * a * kalman_pyy_ + (1.0 - a * a) * sigma * sigma;
}

bool Localiser::kalman_update(const PingMeasurement& m, const PlacedRay& raw_ray,
                              const pose::RovState& s) {
  if (!m.return_m) return false;
  const KalmanConfig& k = config_.kalman;
  Particle& p = particles_[0];
  correct_geometry(raw_ray, s, p.offset, scratch_);
  const Vec3 d = normalized(scratch_.direction);
  const Vec3 u = normalized(cross(normalized(scratch_.plane_normal), d));
  const double r_m = *m.return_m;
  const double r_var = k.range_sigma_m * k.range_sigma_m / k.measurement_weight;
  // How far the map's surface may lie from the return and still be the return's: the gate on
  // the largest range error the prior allows.
  const double max_slope = std::tan(k.max_incidence_deg * kRadPerDegree);
  const double spread = std::sqrt(kalman_pxx_ + kalman_pyy_) * (1.0 + max_slope);
  const double limit = r_m + k.gate_sigmas * std::sqrt(spread * spread + r_var);
  const auto expected = likelihood_.first_surface(m, scratch_, p.map, limit);
  if (!expected) return false;
  // How the expected range changes when the ROV moves: the march repeated with the beam
  // moved lateral_step_m to either side across it and along it, horizontally. Along the beam a
  // wall's range changes by −1 a metre, a floor's or a roof's (met by the fan's edge) by
  // nothing, so neither direction is assumed.
  const Vec3 origin = scratch_.origin;
  const double side_limit = limit + k.lateral_step_m * max_slope;
  const auto moved = [&](Vec3 step) {
    scratch_.origin = origin + step * k.lateral_step_m;
    const auto r = likelihood_.first_surface(m, scratch_, p.map, side_limit);
    scratch_.origin = origin;
    return r;
  };
  const Vec3 across = normalized(Vec3{u.x, u.y, 0.0});
  const Vec3 along = normalized(Vec3{d.x, d.y, 0.0});
  const auto right = moved(across), left = moved(across * -1.0);
  const auto ahead = moved(along), behind = moved(along * -1.0);
  if (!right || !left || !ahead || !behind) return false;
  const double slope = (*right - *left) / (2.0 * k.lateral_step_m);
  const double fall = (*ahead - *behind) / (2.0 * k.lateral_step_m);
  if (!(std::abs(slope) <= max_slope && std::abs(fall) <= 1.0 + max_slope)) return false;
  // H: the change of the expected range per metre of offset, east and north.
  const double hx = fall * along.x + slope * across.x;
  const double hy = fall * along.y + slope * across.y;
  const double phx = kalman_pxx_ * hx + kalman_pxy_ * hy;
  const double phy = kalman_pxy_ * hx + kalman_pyy_ * hy;
  const double innovation_var = hx * phx + hy * phy + r_var;
  const double innovation = r_m - (*expected + k.surface_offset_cells * resolution_m_);
  if (innovation * innovation > k.gate_sigmas * k.gate_sigmas * innovation_var) {
    ++stats_.outside_gate;
    return false;
  }
  const double gx = phx / innovation_var, gy = phy / innovation_var;
  p.offset.shift.x += gx * innovation;
  p.offset.shift.y += gy * innovation;
  fallback_ = p.offset;
  // P − K·(H·P), with H·P = (phx, phy) by symmetry.
  kalman_pxx_ -= gx * phx;
  kalman_pxy_ -= gx * phy;
  kalman_pyy_ -= gy * phy;
  return true;
}

LocaliserEstimate Localiser::kalman_estimate(const PlacedRay& raw_ray, const pose::RovState& s,
                                             PlacedRay* corrected) const {
  return one_map_estimate(raw_ray, s, corrected, kalman_pxx_ + kalman_pyy_,
                          prior_sigmas(s).heading_deg);
}

LocaliserEstimate Localiser::kalman_on_ray(const PlacedRay& raw_ray, const pose::RovState& s,
                                           PlacedRay* corrected) {
  ++stats_.pings;
  if (!started_) {
    started_ = true;
    last_t_ns_ = s.t_ns;
    if (!map_empty_) {
      // A map to continue: the first ping's raw pose is no better than its sigma.
      const double sigma = prior_sigmas(s).horizontal_m;
      kalman_pxx_ = kalman_pyy_ = sigma * sigma;
    }
  } else {
    kalman_predict(s);
  }
  const PingMeasurement m = likelihood_.read(raw_ray);
  scratch_.reading = m.reading;
  bool weighed = false;
  if (!particles_.empty()) {
    if (!matches(raw_ray)) {
      ++stats_.not_matched;
    } else if (!m.usable) {
      ++stats_.not_usable;
    } else {
      weighed = kalman_update(m, raw_ray, s);
    }
    if (weighed) ++stats_.weighed;
  }
  LocaliserEstimate e = kalman_estimate(raw_ray, s, corrected);
  if (corrected != nullptr) corrected->reading = m.reading;
  e.weighed = weighed;
  integrate(raw_ray, s);  // at the corrected offset, with the reading above
  return e;
}

}  // namespace cavemap::mapping::localise
