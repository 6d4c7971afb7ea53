// The survey timeline: legs, their evaluation at a time, and the boat, GPS and tether models.
#include "cavemap/sim/world/survey.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "angles.hpp"
#include "cavemap/sim/world/random.hpp"
#include "survey_builder.hpp"

namespace cavemap::sim::world {
namespace {

constexpr double kTwoPi = 2.0 * std::numbers::pi;

// Minimum-jerk profile (Flash & Hogan 1985): 0 -> 1 with zero velocity and acceleration at
// both ends; the peak rate is 1.875 times the mean.
double min_jerk(double tau) {
  tau = std::clamp(tau, 0.0, 1.0);
  return tau * tau * tau * (10.0 + tau * (-15.0 + 6.0 * tau));
}

double wrap180(double deg) {
  return std::remainder(deg, 360.0);
}
double wrap360(double deg) {
  const double r = std::fmod(deg, 360.0);
  return r < 0.0 ? r + 360.0 : r;
}

// A smooth, bounded wander in [-1, 1]: two sines with seeded phases.
double wander(std::uint64_t key, double t, double period_a, double period_b) {
  const double pa = kTwoPi * unit01(hash_combine(key, 1));
  const double pb = kTwoPi * unit01(hash_combine(key, 2));
  return 0.6 * std::sin(kTwoPi * t / period_a + pa) + 0.4 * std::sin(kTwoPi * t / period_b + pb);
}

// Unit variance: sqrt(2) (0.8 sin + 0.6 sin) has variance 2 (0.64 + 0.36) / 2 = 1.
double unit_process(std::uint64_t key, double t, double period_a, double period_b) {
  const double pa = kTwoPi * unit01(hash_combine(key, 1));
  const double pb = kTwoPi * unit01(hash_combine(key, 2));
  return std::sqrt(2.0) *
         (0.8 * std::sin(kTwoPi * t / period_a + pa) + 0.6 * std::sin(kTwoPi * t / period_b + pb));
}

}  // namespace

std::string_view to_string(SurveyPhase p) {
  return kSurveyPhaseNames.name(p);
}

// ---- Builder ----

Survey::Builder::Builder(std::string name, SurveyMotion motion, Vec3 start, double heading_deg,
                         protocol::SonarMounting mounting, Vec3 boat_anchor)
    : pos_(start), heading_(wrap360(heading_deg)), mounting_(mounting) {
  survey_.name_ = std::move(name);
  survey_.motion_ = std::move(motion);
  survey_.boat_anchor_ = boat_anchor;
}

void Survey::Builder::push(double seconds, SurveyPhase phase, int station, Vec3 to,
                           double heading_to, bool landed, bool wobble) {
  Leg leg;
  leg.t0 = t_;
  leg.t1 = t_ + seconds;
  leg.phase = phase;
  leg.station = station;
  leg.from = pos_;
  leg.to = to;
  leg.heading_from = heading_;
  leg.heading_to = wrap360(heading_to);
  leg.mounting = mounting_;
  leg.landed = landed;
  leg.wobble = wobble;
  survey_.legs_.push_back(leg);
  t_ = leg.t1;
  pos_ = to;
  heading_ = leg.heading_to;
}

void Survey::Builder::hold(double seconds, SurveyPhase phase, int station, bool landed,
                           bool wobble) {
  if (seconds <= 0.0) return;
  push(seconds, phase, station, pos_, heading_, landed, wobble);
}

void Survey::Builder::turn_to(double heading_deg, int station) {
  const double delta = wrap180(heading_deg - heading_);
  if (std::abs(delta) < 1e-6) return;
  const SurveyMotion& m = survey_.motion_;
  push(1.875 * std::abs(delta) / m.turn_rate_dps, SurveyPhase::turn, station, pos_,
       heading_ + delta, false, false);
}

void Survey::Builder::move_to(Vec3 target, SurveyPhase phase, int station, bool face_travel,
                              bool landed_at_end) {
  const SurveyMotion& m = survey_.motion_;
  const double horizontal = std::hypot(target.x - pos_.x, target.y - pos_.y);
  const double vertical = std::abs(target.z - pos_.z);
  if (horizontal < 1e-9 && vertical < 1e-9) return;
  if (face_travel && horizontal > 0.3) {
    turn_to(std::atan2(target.x - pos_.x, target.y - pos_.y) / kDeg, station);
  }
  const double seconds =
      1.875 * std::max(horizontal / m.transit_speed_mps, vertical / m.vertical_speed_mps);
  push(std::max(seconds, 0.5), phase, station, target, heading_, landed_at_end, false);
}

int Survey::Builder::scan(Station station, bool wobble) {
  const SurveyMotion& m = survey_.motion_;
  station.index = static_cast<int>(survey_.stations_.size());
  station.position = pos_;
  station.heading_deg = heading_;
  station.mounting = mounting_;
  hold(m.settle_s, SurveyPhase::settle, station.index, station.landed, wobble);
  station.scan_start_s = t_;
  hold(m.scan_s, SurveyPhase::scan, station.index, station.landed, wobble);
  station.scan_end_s = t_;
  survey_.stations_.push_back(std::move(station));
  return survey_.stations_.back().index;
}

Survey Survey::Builder::finish() {
  Survey s = std::move(survey_);
  // GPS dropouts over the whole survey: exponential gaps and durations.
  const SurveyMotion& m = s.motion_;
  if (m.gps_mean_gap_s > 0.0) {
    const std::uint64_t key = stream_key(m.seed, Stream::gps);
    std::uint64_t i = 0;
    double t = m.gps_mean_gap_s * exponential1(hash_combine(key, i++));
    while (t < s.duration_s()) {
      const double d = m.gps_mean_dropout_s * exponential1(hash_combine(key, i++));
      s.dropouts_.push_back({t, t + d});
      t += d + m.gps_mean_gap_s * exponential1(hash_combine(key, i++));
    }
  }
  for (const TimeWindow& w : m.gps_extra_dropouts) s.dropouts_.push_back(w);
  std::sort(s.dropouts_.begin(), s.dropouts_.end(),
            [](const TimeWindow& a, const TimeWindow& b) { return a.start_s < b.start_s; });
  return s;
}

// ---- Survey ----

bool Survey::gps_valid(double t) const {
  return std::none_of(dropouts_.begin(), dropouts_.end(),
                      [t](const TimeWindow& w) { return w.contains(t); });
}

Vec3 Survey::boat_at(double t) const {
  const std::uint64_t key = stream_key(motion_.seed, Stream::drift);
  const double d = motion_.boat_drift_m;
  return {boat_anchor_.x + d * wander(hash_combine(key, 1), t, 300.0, 110.0),
          boat_anchor_.y + d * wander(hash_combine(key, 2), t, 420.0, 170.0), 0.0};
}

double Survey::boat_heading_at(double t) const {
  const std::uint64_t key = stream_key(motion_.seed, Stream::drift);
  return wrap360(motion_.boat_heading_deg +
                 motion_.boat_swing_deg * wander(hash_combine(key, 3), t, 240.0, 90.0));
}

SurveyState Survey::at(double t) const {
  SurveyState s;
  if (legs_.empty()) return s;
  t = std::clamp(t, 0.0, duration_s());
  s.t_s = t;
  const auto it = std::upper_bound(legs_.begin(), legs_.end(), t,
                                   [](double v, const Leg& l) { return v < l.t1; });
  const Leg& leg = it == legs_.end() ? legs_.back() : *it;

  const auto pose = [this, &leg](double tt, Vec3& p, double& h) {
    const double span = leg.t1 - leg.t0;
    const double f = span > 0.0 ? min_jerk((tt - leg.t0) / span) : 1.0;
    p = leg.from + (leg.to - leg.from) * f;
    h = leg.heading_from + wrap180(leg.heading_to - leg.heading_from) * f;
    if (leg.wobble) {
      // Fade the wobble in and out over 2 s, so the pose stays continuous at the leg's ends.
      const double ramp = std::min({1.0, (tt - leg.t0) / 2.0, (leg.t1 - tt) / 2.0});
      const double env = std::max(ramp, 0.0);
      const std::uint64_t key = stream_key(motion_.seed, Stream::hover);
      const double a = motion_.hover_wobble_m * env;
      p = p + Vec3{a * wander(hash_combine(key, 1), tt, 7.0, 13.0),
                   a * wander(hash_combine(key, 2), tt, 9.0, 17.0),
                   0.5 * a * wander(hash_combine(key, 3), tt, 11.0, 5.0)};
      h += motion_.hover_wobble_deg * env * wander(hash_combine(key, 4), tt, 8.0, 19.0);
    }
  };
  Vec3 p;
  double h = 0.0;
  pose(t, p, h);
  // Velocity by central difference within the leg (the profile is smooth inside it).
  const double dt = 0.01;
  const double ta = std::max(t - dt, leg.t0), tb = std::min(t + dt, leg.t1);
  if (tb > ta) {
    Vec3 pa, pb;
    double ha = 0.0, hb = 0.0;
    pose(ta, pa, ha);
    pose(tb, pb, hb);
    s.velocity = (pb - pa) * (1.0 / (tb - ta));
  }
  s.rov.position = p;
  s.rov.heading_deg = wrap360(h);
  s.depth_m = -p.z;
  s.mounting = leg.mounting;
  s.phase = leg.phase;
  s.station = leg.station;
  s.scanning = leg.phase == SurveyPhase::scan;
  // A landing move is on the bottom only once it has arrived.
  s.landed = leg.landed && (leg.from == leg.to || t >= leg.t1);
  s.boat = boat_at(t);
  s.boat_heading_deg = boat_heading_at(t);
  s.gps_valid = gps_valid(t);
  s.tether_length_m = motion_.tether_slack * mapping::norm(p - s.boat);
  s.tether_sigma_m =
      motion_.tether_sigma_m +
      motion_.tether_growth * std::max(0.0, s.tether_length_m - motion_.tether_sensored_m);
  const std::uint64_t key = stream_key(motion_.seed, Stream::tether);
  s.tether_error = Vec3{unit_process(hash_combine(key, 1), t, 90.0, 35.0),
                        unit_process(hash_combine(key, 2), t, 110.0, 41.0),
                        unit_process(hash_combine(key, 3), t, 70.0, 29.0)} *
                   s.tether_sigma_m;
  return s;
}

mapping::HeadFrame Survey::head_at(double t) const {
  const SurveyState s = at(t);
  return mapping::head_frame(s.rov, s.mounting);
}

}  // namespace cavemap::sim::world
