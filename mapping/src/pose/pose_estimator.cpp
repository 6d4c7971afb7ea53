#include "cavemap/mapping/pose/pose_estimator.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <tuple>
#include <utility>

#include <fmt/format.h>

#include "cavemap/mapping/pose/angles.hpp"
#include "cavemap/protocol/common/log.hpp"
#include "cavemap/protocol/common/log_throttle.hpp"

namespace cavemap::mapping::pose {
namespace {

constexpr double kNsPerS = 1e9;

// A jump is a move beyond max_speed · dt plus this many (summed) sigmas of the two samples:
// the gate is for blunders (a tether solution 80 m away for one sample), not for noise.
constexpr double kJumpSigmas = 3.0;
// Consecutive jumps after which the new place is believed (the source was re-initialised).
constexpr int kJumpsToReacquire = 3;
// The geoid lies within about -107 m .. +86 m of the WGS84 ellipsoid (EGM2008).
constexpr double kMaxGeoidSepM = 150.0;
// Fastest plausible speed over ground a receiver could report for a boat (~190 knots).
constexpr double kMaxGnssSpeedMps = 100.0;

std::int64_t to_ns(double seconds) {
  return static_cast<std::int64_t>(std::llround(seconds * kNsPerS));
}
double to_s(std::int64_t ns) {
  return static_cast<double>(ns) / kNsPerS;
}

ReadLimits limits(double hold_max_s, double sigma_rate) {
  return ReadLimits{to_ns(hold_max_s), sigma_rate};
}

double lerp(double a, double b, double f) {
  return a + f * (b - a);
}

// (forward, starboard) in boat axes -> (east, north), for a true heading
// (docs/protocols/nmea-kcf.md, "From boat fix and tether offset to the ROV": dN = x cos ψ - y sin
// ψ, dE = x sin ψ + y cos ψ).
std::pair<double, double> boat_axes_to_east_north(double forward, double starboard,
                                                  double heading_deg) {
  const double c = std::cos(deg_to_rad(heading_deg));
  const double s = std::sin(deg_to_rad(heading_deg));
  return {forward * s + starboard * c, forward * c - starboard * s};
}

// A magnetic-frame offset to true north by the declination D, east positive
// (docs/protocols/nmea-kcf.md, "From boat fix and tether offset to the ROV": dN = dN_m cos D - dE_m
// sin D, dE = dN_m sin D + dE_m cos D).
std::pair<double, double> magnetic_to_east_north(double n_m, double e_m, double declination_deg) {
  const double c = std::cos(deg_to_rad(declination_deg));
  const double s = std::sin(deg_to_rad(declination_deg));
  return {n_m * s + e_m * c, n_m * c - e_m * s};
}

bool finite(const std::optional<double>& v) {
  return !v || std::isfinite(*v);
}

// A field that is present but no receiver could have meant: the reason and the words.
using Problem = std::pair<Rejection, std::string>;

std::optional<Problem> check_fix(const protocol::GnssFix& fix) {
  for (const auto& [name, value] :
       {std::pair{"latitude", fix.lat_deg}, std::pair{"longitude", fix.lon_deg},
        std::pair{"geoid separation", fix.geoid_sep_m}, std::pair{"HDOP", fix.hdop},
        std::pair{"speed", fix.speed_mps}, std::pair{"course", fix.course_deg},
        std::pair{"magnetic variation", fix.magvar_deg}}) {
    if (!finite(value))
      return Problem{Rejection::not_finite, fmt::format("{} is {}", name, *value)};
  }
  if (fix.lat_deg && std::abs(*fix.lat_deg) > 90.0) {
    return Problem{Rejection::out_of_range, fmt::format("latitude {} beyond ±90°", *fix.lat_deg)};
  }
  if (fix.lon_deg && std::abs(*fix.lon_deg) > 180.0) {
    return Problem{Rejection::out_of_range, fmt::format("longitude {} beyond ±180°", *fix.lon_deg)};
  }
  if (fix.valid && fix.lat_deg && fix.lon_deg && *fix.lat_deg == 0.0 && *fix.lon_deg == 0.0) {
    return Problem{Rejection::out_of_range, "0°, 0°: a receiver's placeholder, not a position"};
  }
  if (fix.geoid_sep_m && std::abs(*fix.geoid_sep_m) > kMaxGeoidSepM) {
    return Problem{Rejection::out_of_range, fmt::format("geoid separation {} m beyond ±{} m",
                                                        *fix.geoid_sep_m, kMaxGeoidSepM)};
  }
  if (fix.hdop && *fix.hdop <= 0.0) {
    return Problem{Rejection::out_of_range, fmt::format("HDOP {} is not positive", *fix.hdop)};
  }
  if (fix.speed_mps && (*fix.speed_mps < 0.0 || *fix.speed_mps > kMaxGnssSpeedMps)) {
    return Problem{Rejection::out_of_range,
                   fmt::format("speed {} m/s outside 0..{}", *fix.speed_mps, kMaxGnssSpeedMps)};
  }
  if (fix.course_deg && (*fix.course_deg < 0.0 || *fix.course_deg > 360.0)) {
    return Problem{Rejection::out_of_range,
                   fmt::format("course {}° outside 0..360", *fix.course_deg)};
  }
  if (fix.magvar_deg && std::abs(*fix.magvar_deg) > 180.0) {
    return Problem{Rejection::out_of_range,
                   fmt::format("magnetic variation {}° beyond ±180", *fix.magvar_deg)};
  }
  return std::nullopt;
}

std::optional<Problem> check_heading(std::string_view name, double deg) {
  if (!std::isfinite(deg))
    return Problem{Rejection::not_finite, fmt::format("{} is {}", name, deg)};
  if (deg < 0.0 || deg > 360.0) {
    return Problem{Rejection::out_of_range, fmt::format("{} {}° outside 0..360", name, deg)};
  }
  return std::nullopt;
}

}  // namespace

std::string_view to_string(Source s) {
  return kSourceNames.name(s);
}

std::optional<Source> source_of_device(std::string_view device) {
  for (std::size_t i = 0; i < kSourceCount; ++i) {
    const auto s = static_cast<Source>(i);
    if (device == to_string(s)) return s;
  }
  return std::nullopt;
}

std::string_view to_string(Rejection r) {
  return kRejectionNames.name(r);
}

std::uint64_t SourceCounters::rejected_total() const {
  std::uint64_t n = 0;
  for (std::uint64_t r : rejected) n += r;
  return n;
}

bool PoseEstimator::JumpGate::passes(double distance, double dt_s, double max_speed,
                                     double tolerance) {
  if (distance <= max_speed * dt_s + tolerance) {
    consecutive = 0;
    return true;
  }
  if (++consecutive >= kJumpsToReacquire) {
    consecutive = 0;
    return true;
  }
  return false;
}

PoseEstimator::PoseEstimator(PoseConfig config)
    : config_(std::move(config)), log_(log::get("pose")), tether_mode_(config_.tether.mode) {
  if (config_.anchor) {
    frame_.emplace(*config_.anchor);
    log_->info("anchor (configured): {:.8f}°, {:.8f}°, mean sea level at {:.3f} m ellipsoidal",
               config_.anchor->lat_deg, config_.anchor->lon_deg, config_.anchor->height_m);
  }
}

PoseEstimator::~PoseEstimator() = default;

void PoseEstimator::on_anchor(std::function<void(const GeoAnchor&)> listener) {
  anchor_listener_ = std::move(listener);
}

std::optional<std::int64_t> PoseEstimator::corrected_time(Source s,
                                                          const protocol::RxTime& t) const {
  double latency_ms = 0.0;
  switch (s) {
    case Source::gps:
      latency_ms = config_.latency.gps_ms;
      break;
    case Source::tether:
      latency_ms = config_.latency.tether_ms;
      break;
    case Source::rov:
      latency_ms = config_.latency.rov_ms;
      break;
    case Source::sonar:
      latency_ms = config_.latency.sonar_ms;
      break;
    case Source::count_:
      break;
  }
  if (t.steady_ns < 0 || t.steady_ns > kMaxTimeNs) return std::nullopt;
  // Both terms are bounded (kMaxTimeNs, 10 s of latency): no overflow.
  return t.steady_ns - to_ns(latency_ms * 1e-3);
}

bool PoseEstimator::ray_needs(Source s) const {
  switch (s) {
    case Source::rov:
    case Source::tether:
      return true;
    case Source::gps:
      // Absolute tether fixes are already resolved against KCF's own GPS
      // (docs/protocols/nmea-kcf.md, "From boat fix and tether offset to the ROV").
      return config_.boat.position == BoatPositionSource::gps &&
             tether_mode_ != TetherMode::absolute;
    case Source::sonar:
    case Source::count_:
      break;
  }
  return false;
}

double PoseEstimator::hold_error_m(Source s, std::int64_t t_ns, double range_m) const {
  const auto age_s = [t_ns](const auto& series) {
    const auto* last = series.latest();
    if (last == nullptr) return std::numeric_limits<double>::infinity();
    return std::max(0.0, static_cast<double>(t_ns - last->t_ns) * 1e-9);
  };
  switch (s) {
    case Source::gps:
      return config_.boat.drift_mps * age_s(boat_position_);
    case Source::tether:
      if (tether_mode_ == TetherMode::relative) {
        return config_.tether.rov_speed_mps * age_s(tether_offset_);
      }
      if (tether_mode_ == TetherMode::absolute) {
        return config_.tether.rov_speed_mps * age_s(tether_absolute_);
      }
      return std::numeric_limits<double>::infinity();
    case Source::rov: {
      // The heading series rov_heading_at() reads first.
      const bool true_first = !config_.declination_deg && !rov_heading_true_.empty();
      const double heading_age =
          true_first ? age_s(rov_heading_true_) : age_s(rov_heading_magnetic_);
      return std::hypot(config_.rov.vertical_speed_mps * age_s(depth_),
                        deg_to_rad(config_.rov.turn_rate_dps * heading_age) * range_m);
    }
    case Source::sonar:
    case Source::count_:
      break;
  }
  return 0.0;
}

IngestOutcome PoseEstimator::ingest(std::string_view device, const protocol::Record& record) {
  const auto source = source_of_device(device);
  if (!source || *source == Source::sonar) return {};
  const protocol::RxTime rx = protocol::record_time(record);
  const auto relevant = std::visit(
      [&](const auto& r) {
        using R = std::decay_t<decltype(r)>;
        switch (*source) {
          case Source::gps:
            return std::is_same_v<R, protocol::GnssFix> ||
                   std::is_same_v<R, protocol::GnssHeading> ||
                   std::is_same_v<R, protocol::GnssVelocity>;
          case Source::tether:
            return std::is_same_v<R, protocol::GnssFix> ||
                   std::is_same_v<R, protocol::TetherOffset>;
          case Source::rov:
            return std::is_same_v<R, protocol::RovTelemetry>;
          default:
            return false;
        }
      },
      record);
  if (!relevant) {
    ++counters_[index(*source)].ignored;
    return {};
  }
  const auto t = corrected_time(*source, rx);
  if (!t) {
    return reject(*source, Rejection::bad_time,
                  fmt::format("receive time {} ns is not a monotonic clock's", rx.steady_ns));
  }
  // What a waiting ray needs from the GPS is the boat's position after it: a fix (valid or
  // not) says whether there is one; a heading or a VTG does not.
  const bool position_news =
      *source != Source::gps || std::holds_alternative<protocol::GnssFix>(record);
  if (position_news && *t > seen_until_[index(*source)]) seen_until_[index(*source)] = *t;

  if (*source == Source::gps) {
    if (const auto* fix = std::get_if<protocol::GnssFix>(&record)) return on_boat_fix(*fix, *t);
    if (const auto* h = std::get_if<protocol::GnssHeading>(&record)) return on_boat_heading(*h, *t);
    return on_boat_velocity(std::get<protocol::GnssVelocity>(record), *t);
  }
  if (*source == Source::tether) {
    if (const auto* fix = std::get_if<protocol::GnssFix>(&record)) return on_tether_fix(*fix, *t);
    return on_tether_offset(std::get<protocol::TetherOffset>(record), *t);
  }
  return on_rov(std::get<protocol::RovTelemetry>(record), *t);
}

IngestOutcome PoseEstimator::reject(Source s, Rejection why, std::string detail) {
  const std::uint64_t n = ++counters_[index(s)].rejected[static_cast<std::size_t>(why)];
  if (log::kRepeatedWarning.logs(n)) {
    log_->warn("{} record rejected ({}): {}{}", to_string(s), to_string(why), detail,
               log::kRepeatedWarning.counts(n) ? fmt::format(" [{} so far]", n) : std::string());
  }
  return {IngestOutcome::Kind::rejected, why, std::move(detail)};
}

std::optional<IngestOutcome> PoseEstimator::jump_check(Source s, JumpGate& gate,
                                                       const SampleSeries<EastNorth>& series,
                                                       EastNorth at, double sigma, std::int64_t t,
                                                       double hold_max_s, double max_speed_mps,
                                                       std::string_view what) {
  const auto* last = series.latest();
  if (last == nullptr) return std::nullopt;
  const double dt = to_s(t - last->t_ns);
  const double distance = std::hypot(at.east - last->value.east, at.north - last->value.north);
  if (dt > hold_max_s ||
      gate.passes(distance, dt, max_speed_mps, kJumpSigmas * (sigma + last->sigma))) {
    return std::nullopt;
  }
  return reject(s, Rejection::jump,
                fmt::format("{} {:.1f} m from the last one {:.2f} s before (limit {} m/s)", what,
                            distance, dt, max_speed_mps));
}

IngestOutcome PoseEstimator::accept(Source s) {
  ++counters_[index(s)].accepted;
  return {IngestOutcome::Kind::accepted, Rejection::bad_time, {}};
}

IngestOutcome PoseEstimator::no_fix(Source s, std::string_view what) {
  ++counters_[index(s)].no_fix;
  if (!lost_[index(s)]) {
    lost_[index(s)] = true;
    log_->warn("{}: no fix; holding the last one while its sigma grows", what);
  }
  return {IngestOutcome::Kind::no_fix, Rejection::bad_time, {}};
}

void PoseEstimator::fix_back(Source s, std::int64_t t, std::string_view what) {
  const std::size_t i = index(s);
  if (lost_[i]) {
    lost_[i] = false;
    log_->info("{}: fix back{}", what,
               last_good_t_[i] > 0 ? fmt::format(" after {:.1f} s", to_s(t - last_good_t_[i]))
                                   : std::string());
  }
  last_good_t_[i] = t;
}

template <class T>
std::optional<IngestOutcome> PoseEstimator::order_check(Source s, const SampleSeries<T>& series,
                                                        std::int64_t t, std::string_view what) {
  switch (series.check(t)) {
    case SeriesOrder::ok:
      return std::nullopt;
    case SeriesOrder::duplicate:
      return reject(s, Rejection::duplicate,
                    fmt::format("{} at the same receive time as the previous one", what));
    case SeriesOrder::out_of_order:
      break;
  }
  return reject(s, Rejection::out_of_order,
                fmt::format("{} {:.3f} s older than the previous one", what,
                            to_s(series.latest()->t_ns - t)));
}

void PoseEstimator::anchor_at(const protocol::GnssFix& fix, Source from) {
  GeoAnchor a;
  a.lat_deg = *fix.lat_deg;
  a.lon_deg = *fix.lon_deg;
  a.geoid_known = fix.geoid_sep_m.has_value();
  // Mean sea level under the fix (MSL altitude 0 + geoid separation): z = 0 is the surface.
  a.height_m = fix.geoid_sep_m.value_or(0.0);
  a.source = std::string(to_string(from));
  a.utc_ns = fix.time.utc_ns;
  frame_.emplace(a);
  log_->info("anchor: {:.8f}°, {:.8f}°, mean sea level at {:.3f} m ellipsoidal{}, from the {} fix",
             a.lat_deg, a.lon_deg, a.height_m,
             a.geoid_known ? "" : " (no geoid separation in the fix: geoid taken as 0)", a.source);
  if (anchor_listener_) anchor_listener_(a);
}

void PoseEstimator::add_cog(std::optional<double> course, std::optional<double> speed,
                            std::int64_t t) {
  // Course over ground says where the boat goes, which is its heading only while it moves
  // (docs/protocols/nmea-kcf.md, "From boat fix and tether offset to the ROV"); below the gate it
  // is noise.
  if (!course || !speed || *speed < config_.boat.cog_min_speed_mps) return;
  if (boat_cog_.check(t) != SeriesOrder::ok) return;  // the same fix's RMC after its VTG
  boat_cog_.push({t, wrap_360(*course), config_.boat.cog_sigma_deg});
}

IngestOutcome PoseEstimator::on_boat_fix(const protocol::GnssFix& fix, std::int64_t t) {
  constexpr Source kS = Source::gps;
  if (auto p = check_fix(fix)) return reject(kS, p->first, "boat fix: " + p->second);
  if (!fix.valid || !fix.lat_deg || !fix.lon_deg) return no_fix(kS, "boat GPS");
  if (fix.hdop && *fix.hdop > config_.boat.max_hdop) {
    return reject(
        kS, Rejection::poor_fix,
        fmt::format("boat fix HDOP {} above boat.max_hdop {}", *fix.hdop, config_.boat.max_hdop));
  }
  if (fix.magvar_deg) gps_magvar_deg_ = *fix.magvar_deg;
  if (!frame_) anchor_at(fix, kS);
  add_cog(fix.course_deg, fix.speed_mps, t);
  // GGA, RMC and GLL of one epoch are one position: the first becomes the sample.
  if (fix.utc && last_boat_epoch_ && *fix.utc == *last_boat_epoch_) return accept(kS);

  if (auto o = order_check(kS, boat_position_, t, "boat fix")) return *o;
  const Vec3 p = frame_->to_local({*fix.lat_deg, *fix.lon_deg, frame_->anchor().height_m});
  const double sigma = config_.boat.gps_sigma_m * fix.hdop.value_or(1.0);
  if (auto j = jump_check(kS, boat_gate_, boat_position_, {p.x, p.y}, sigma, t,
                          config_.boat.hold_max_s, config_.boat.max_speed_mps, "boat fix")) {
    return *j;
  }
  fix_back(kS, t, "boat GPS");
  boat_position_.push({t, {p.x, p.y}, sigma});
  last_boat_epoch_ = fix.utc;
  return accept(kS);
}

IngestOutcome PoseEstimator::on_boat_heading(const protocol::GnssHeading& h, std::int64_t t) {
  constexpr Source kS = Source::gps;
  if (auto p = check_heading("boat true heading", h.true_deg))
    return reject(kS, p->first, p->second);
  if (auto o = order_check(kS, boat_true_heading_, t, "boat true heading")) return *o;
  boat_true_heading_.push({t, wrap_360(h.true_deg), config_.boat.true_heading_sigma_deg});
  return accept(kS);
}

IngestOutcome PoseEstimator::on_boat_velocity(const protocol::GnssVelocity& v, std::int64_t t) {
  constexpr Source kS = Source::gps;
  if (!finite(v.course_true_deg) || !finite(v.speed_mps)) {
    return reject(kS, Rejection::not_finite, "VTG course or speed is not a number");
  }
  if (v.course_true_deg && (*v.course_true_deg < 0.0 || *v.course_true_deg > 360.0)) {
    return reject(kS, Rejection::out_of_range,
                  fmt::format("VTG course {}° outside 0..360", *v.course_true_deg));
  }
  if (v.speed_mps && (*v.speed_mps < 0.0 || *v.speed_mps > kMaxGnssSpeedMps)) {
    return reject(kS, Rejection::out_of_range,
                  fmt::format("VTG speed {} m/s outside 0..{}", *v.speed_mps, kMaxGnssSpeedMps));
  }
  add_cog(v.course_true_deg, v.speed_mps, t);
  return accept(kS);
}

bool PoseEstimator::choose_tether_mode(TetherMode wanted) {
  if (tether_mode_ == TetherMode::detect) {
    tether_mode_ = wanted;
    log_->info("tether mode: {} (from the first tether record)",
               wanted == TetherMode::absolute ? "absolute (ROV fixes)" : "relative (offsets)");
  }
  return tether_mode_ == wanted;
}

IngestOutcome PoseEstimator::on_tether_fix(const protocol::GnssFix& fix, std::int64_t t) {
  constexpr Source kS = Source::tether;
  if (auto p = check_fix(fix)) return reject(kS, p->first, "tether fix: " + p->second);
  if (!choose_tether_mode(TetherMode::absolute)) {
    return reject(kS, Rejection::wrong_mode, "a position fix from a tether in relative mode");
  }
  if (!fix.valid || !fix.lat_deg || !fix.lon_deg) return no_fix(kS, "tether");
  if (auto o = order_check(kS, tether_absolute_, t, "tether fix")) return *o;
  if (!frame_) anchor_at(fix, kS);
  const Vec3 p = frame_->to_local({*fix.lat_deg, *fix.lon_deg, frame_->anchor().height_m});
  if (const auto boat = boat_at(t)) {
    const double distance = std::hypot(p.x - boat->value.east, p.y - boat->value.north);
    if (distance > config_.tether.max_range_m + kJumpSigmas * boat->sigma) {
      return reject(kS, Rejection::too_far,
                    fmt::format("tether fix {:.1f} m from the boat (tether.max_range_m {})",
                                distance, config_.tether.max_range_m));
    }
  }
  const double sigma = config_.tether.sigma_m;
  if (auto j = jump_check(kS, tether_gate_, tether_absolute_, {p.x, p.y}, sigma, t,
                          config_.tether.hold_max_s, config_.tether.rov_speed_mps, "tether fix")) {
    return *j;
  }
  fix_back(kS, t, "tether");
  tether_absolute_.push({t, {p.x, p.y}, sigma});
  return accept(kS);
}

IngestOutcome PoseEstimator::on_tether_offset(const protocol::TetherOffset& o, std::int64_t t) {
  constexpr Source kS = Source::tether;
  if (o.valid) {
    if (!std::isfinite(o.dn_m) || !std::isfinite(o.de_m) || !std::isfinite(o.dd_m)) {
      return reject(
          kS, Rejection::not_finite,
          fmt::format("tether offset ({}, {}, {}) is not finite", o.dn_m, o.de_m, o.dd_m));
    }
    if (o.frame != 'T' && o.frame != 'M' && o.frame != 'B') {
      return reject(
          kS, Rejection::out_of_range,
          fmt::format("tether offset frame '{}' is not T, M or B", static_cast<int>(o.frame)));
    }
  }
  if (!choose_tether_mode(TetherMode::relative)) {
    return reject(kS, Rejection::wrong_mode, "an offset from a tether in absolute mode");
  }
  if (!o.valid) return no_fix(kS, "tether");
  if (auto bad = order_check(kS, tether_offset_, t, "tether offset")) return *bad;
  const double horizontal = std::hypot(o.dn_m, o.de_m);
  if (horizontal > config_.tether.max_range_m || std::abs(o.dd_m) > config_.tether.max_range_m) {
    return reject(kS, Rejection::too_far,
                  fmt::format("tether offset ({:.1f}, {:.1f}, {:.1f}) m beyond "
                              "tether.max_range_m {}",
                              o.dn_m, o.de_m, o.dd_m, config_.tether.max_range_m));
  }
  const double sigma = config_.tether.sigma_m;
  if (const auto* last = tether_offset_.latest(); last != nullptr && last->value.frame == o.frame) {
    const double dt = to_s(t - last->t_ns);
    const double distance = std::hypot(o.dn_m - last->value.n, o.de_m - last->value.e);
    if (dt <= config_.tether.hold_max_s &&
        !tether_gate_.passes(distance, dt, config_.tether.rov_speed_mps,
                             kJumpSigmas * (sigma + last->sigma))) {
      return reject(kS, Rejection::jump,
                    fmt::format("tether offset moved {:.1f} m in {:.2f} s (limit {} m/s)", distance,
                                dt, config_.tether.rov_speed_mps));
    }
  }
  fix_back(kS, t, "tether");
  tether_offset_.push({t, {o.dn_m, o.de_m, o.frame}, sigma});
  return accept(kS);
}

IngestOutcome PoseEstimator::on_rov(const protocol::RovTelemetry& r, std::int64_t t) {
  constexpr Source kS = Source::rov;
  // One record carries every ROV channel at one time: order is checked once, for the record.
  if (t < last_rov_t_) {
    return reject(kS, Rejection::out_of_order,
                  fmt::format("ROV telemetry {:.3f} s older than the previous record",
                              to_s(last_rov_t_ - t)));
  }
  if (t == last_rov_t_) {
    return reject(kS, Rejection::duplicate,
                  "ROV telemetry at the same receive time as the previous record");
  }
  // Each field stands alone: a bad depth does not cost a good heading.
  std::optional<IngestOutcome> first_rejection;
  bool used = false;
  const auto bad = [&](const Problem& p) {
    IngestOutcome o = reject(kS, p.first, p.second);
    if (!first_rejection) first_rejection = std::move(o);
  };
  if (r.heading_true_deg) {
    if (auto p = check_heading("ROV true heading", *r.heading_true_deg)) {
      bad(*p);
    } else {
      rov_heading_true_.push({t, wrap_360(*r.heading_true_deg), config_.rov.compass_sigma_deg});
      used = true;
    }
  }
  if (r.heading_mag_deg) {
    if (auto p = check_heading("ROV magnetic heading", *r.heading_mag_deg)) {
      bad(*p);
    } else {
      rov_heading_magnetic_.push({t, wrap_360(*r.heading_mag_deg), config_.rov.compass_sigma_deg});
      used = true;
    }
  }
  if (r.depth_m) {
    const double d = *r.depth_m;
    const auto* last = depth_.latest();
    if (!std::isfinite(d)) {
      bad({Rejection::not_finite, fmt::format("depth is {}", d)});
    } else if (d < config_.rov.min_depth_m || d > config_.rov.max_depth_m) {
      bad({Rejection::out_of_range,
           fmt::format("depth {} m outside rov.min_depth_m {} .. "
                       "rov.max_depth_m {}",
                       d, config_.rov.min_depth_m, config_.rov.max_depth_m)});
    } else if (last != nullptr && to_s(t - last->t_ns) <= config_.rov.depth_hold_max_s &&
               !depth_gate_.passes(std::abs(d - last->value), to_s(t - last->t_ns),
                                   config_.rov.vertical_speed_mps,
                                   kJumpSigmas * 2.0 * config_.rov.depth_sigma_m)) {
      bad({Rejection::jump,
           fmt::format("depth {:.2f} m after {:.2f} m {:.2f} s before (limit {} "
                       "m/s)",
                       d, last->value, to_s(t - last->t_ns), config_.rov.vertical_speed_mps)});
    } else {
      depth_.push({t, d, config_.rov.depth_sigma_m});
      used = true;
    }
  }
  if (config_.rov.use_attitude && r.pitch_deg && r.roll_deg) {
    const double pitch = *r.pitch_deg;
    const double roll = *r.roll_deg;
    if (!std::isfinite(pitch) || !std::isfinite(roll)) {
      bad({Rejection::not_finite, fmt::format("pitch {} / roll {}", pitch, roll)});
    } else if (std::abs(pitch) > 90.0 || std::abs(roll) > 180.0) {
      bad({Rejection::out_of_range,
           fmt::format("pitch {}° beyond ±90 or roll {}° beyond ±180", pitch, roll)});
    } else {
      attitude_.push({t, {pitch, roll}, 0.0});
      used = true;
    }
  }
  if (used || first_rejection) last_rov_t_ = t;
  if (used) ++counters_[index(kS)].accepted;
  if (first_rejection) return *first_rejection;
  if (!used) {
    ++counters_[index(kS)].ignored;
    return {};
  }
  return {IngestOutcome::Kind::accepted, Rejection::bad_time, {}};
}

PoseEstimator::Declination PoseEstimator::declination() const {
  if (config_.declination_deg) {
    return {*config_.declination_deg, config_.declination_sigma_deg, true};
  }
  if (gps_magvar_deg_) return {*gps_magvar_deg_, config_.declination_sigma_deg, true};
  return {0.0, config_.declination_unknown_sigma_deg, false};
}

std::optional<Reading<PoseEstimator::EastNorth>> PoseEstimator::boat_at(std::int64_t t) const {
  if (config_.boat.position == BoatPositionSource::fixed) {
    return Reading<EastNorth>{{0.0, 0.0}, 0.0, 0.0, false};
  }
  return boat_position_.at(t, limits(config_.boat.hold_max_s, config_.boat.drift_mps),
                           [](const EastNorth& a, const EastNorth& b, double f) {
                             return EastNorth{lerp(a.east, b.east, f), lerp(a.north, b.north, f)};
                           });
}

std::optional<PoseEstimator::Heading> PoseEstimator::boat_heading_at(std::int64_t t) const {
  const ReadLimits lim = limits(config_.boat.heading_hold_max_s, config_.boat.turn_rate_dps);
  if (auto h = boat_true_heading_.at(t, lim, lerp_heading_deg)) {
    return Heading{h->value, h->sigma, HeadingSource::true_heading};
  }
  if (auto h = boat_cog_.at(t, lim, lerp_heading_deg)) {
    return Heading{h->value, h->sigma, HeadingSource::course_over_ground};
  }
  if (config_.boat.heading_deg) {
    return Heading{wrap_360(*config_.boat.heading_deg), config_.boat.fixed_heading_sigma_deg,
                   HeadingSource::configured};
  }
  return std::nullopt;
}

std::optional<PoseEstimator::Heading> PoseEstimator::rov_heading_at(std::int64_t t) const {
  const ReadLimits lim = limits(config_.rov.heading_hold_max_s, config_.rov.turn_rate_dps);
  // A configured declination overrides the driver's; otherwise the driver's true heading (it
  // applied the GPS's variation or its own setting) comes first.
  const bool prefer_true = !config_.declination_deg;
  if (prefer_true) {
    if (auto h = rov_heading_true_.at(t, lim, lerp_heading_deg)) {
      return Heading{h->value, h->sigma, HeadingSource::true_heading};
    }
  }
  if (auto h = rov_heading_magnetic_.at(t, lim, lerp_heading_deg)) {
    const Declination d = declination();
    return Heading{wrap_360(h->value + d.deg), std::hypot(h->sigma, d.sigma_deg),
                   d.known ? HeadingSource::magnetic : HeadingSource::magnetic_unknown_declination};
  }
  if (!prefer_true) {
    if (auto h = rov_heading_true_.at(t, lim, lerp_heading_deg)) {
      return Heading{h->value, h->sigma, HeadingSource::true_heading};
    }
  }
  return std::nullopt;
}

tl::expected<RovState, UnknownReason> PoseEstimator::state_at(std::int64_t t) const {
  if (!frame_) return tl::unexpected(UnknownReason::no_anchor);
  RovState s;
  s.t_ns = t;

  // The tether's base: the boat antenna plus the lever arm, in boat axes.
  const auto boat = boat_at(t);
  const auto boat_heading = boat_heading_at(t);
  double base_e = 0.0;
  double base_n = 0.0;
  double base_var = 0.0;  // squared sigma of the base's position
  if (boat) {
    s.boat_known = true;
    s.boat_antenna = {boat->value.east, boat->value.north, 0.0};
    base_e = boat->value.east;
    base_n = boat->value.north;
    base_var = boat->sigma * boat->sigma;
  }
  if (boat_heading) {
    s.boat_heading_deg = boat_heading->deg;
    s.boat_heading_source = boat_heading->source;
  }
  const double arm =
      std::hypot(config_.boat.lever_arm_forward_m, config_.boat.lever_arm_starboard_m);
  if (arm > 0.0) {
    if (boat_heading) {
      const auto [de, dn] = boat_axes_to_east_north(
          config_.boat.lever_arm_forward_m, config_.boat.lever_arm_starboard_m, boat_heading->deg);
      base_e += de;
      base_n += dn;
      const double swing = arm * deg_to_rad(boat_heading->sigma_deg);
      base_var += swing * swing;
    } else {
      // No heading to turn the arm with: the base is somewhere on a circle of the arm's
      // radius around the antenna. Keep the antenna and say so in sigma.
      base_var += arm * arm;
    }
  }

  switch (tether_mode_) {
    case TetherMode::detect:
      return tl::unexpected(UnknownReason::no_tether);
    case TetherMode::absolute: {
      const auto r = tether_absolute_.at(
          t, limits(config_.tether.hold_max_s, config_.tether.rov_speed_mps),
          [](const EastNorth& a, const EastNorth& b, double f) {
            return EastNorth{lerp(a.east, b.east, f), lerp(a.north, b.north, f)};
          });
      if (!r) return tl::unexpected(UnknownReason::no_tether);
      s.position.x = r->value.east;
      s.position.y = r->value.north;
      // KCF resolved the offset against its own GPS: the boat's sigma is inside its answer.
      if (boat) s.tether_distance_m = std::hypot(r->value.east - base_e, r->value.north - base_n);
      s.sigma_horizontal_m = r->sigma + config_.tether.sigma_per_m * s.tether_distance_m;
      break;
    }
    case TetherMode::relative: {
      if (!boat) return tl::unexpected(UnknownReason::no_boat_position);
      const auto r =
          tether_offset_.at(t, limits(config_.tether.hold_max_s, config_.tether.rov_speed_mps),
                            [](const Offset& a, const Offset& b, double f) {
                              if (a.frame != b.frame) return f < 0.5 ? a : b;
                              return Offset{lerp(a.n, b.n, f), lerp(a.e, b.e, f), a.frame};
                            });
      if (!r) return tl::unexpected(UnknownReason::no_tether);
      const double length = std::hypot(r->value.n, r->value.e);
      double de = r->value.e;
      double dn = r->value.n;
      double turn_var = 0.0;  // sigma^2 from the angle the offset is turned by
      if (r->value.frame == 'M') {
        const Declination d = declination();
        std::tie(de, dn) = magnetic_to_east_north(r->value.n, r->value.e, d.deg);
        const double swing = length * deg_to_rad(d.sigma_deg);
        turn_var = swing * swing;
      } else if (r->value.frame == 'B') {
        if (!boat_heading) return tl::unexpected(UnknownReason::no_boat_heading);
        std::tie(de, dn) = boat_axes_to_east_north(r->value.n, r->value.e, boat_heading->deg);
        const double swing = length * deg_to_rad(boat_heading->sigma_deg);
        turn_var = swing * swing;
      }
      s.position.x = base_e + de;
      s.position.y = base_n + dn;
      s.tether_distance_m = length;
      const double tether_sigma = r->sigma + config_.tether.sigma_per_m * length;
      s.sigma_horizontal_m = std::sqrt(base_var + tether_sigma * tether_sigma + turn_var);
      break;
    }
  }

  const auto depth =
      depth_.at(t, limits(config_.rov.depth_hold_max_s, config_.rov.vertical_speed_mps), lerp);
  if (!depth) return tl::unexpected(UnknownReason::no_depth);
  s.position.z = -depth->value;  // z = 0 is mean sea level at the anchor (local_frame.hpp)
  s.sigma_vertical_m = depth->sigma;

  const auto heading = rov_heading_at(t);
  if (!heading) return tl::unexpected(UnknownReason::no_heading);
  s.heading_deg = heading->deg;
  s.sigma_heading_deg = heading->sigma_deg;
  s.heading_source = heading->source;

  if (config_.rov.use_attitude) {
    if (const auto a = attitude_.at(
            t, limits(config_.rov.attitude_hold_max_s, 0.0),
            [](const Attitude& x, const Attitude& y, double f) {
              return Attitude{lerp(x.pitch_deg, y.pitch_deg, f), lerp(x.roll_deg, y.roll_deg, f)};
            })) {
      s.pitch_deg = a->value.pitch_deg;
      s.roll_deg = a->value.roll_deg;
      s.attitude_measured = true;
    }
  }
  return s;
}

void PoseEstimator::prune_before(std::int64_t t) {
  const auto keep = [t](auto& series, double hold_s) { series.prune_before(t - to_ns(hold_s)); };
  keep(boat_position_, config_.boat.hold_max_s);
  keep(boat_true_heading_, config_.boat.heading_hold_max_s);
  keep(boat_cog_, config_.boat.heading_hold_max_s);
  keep(tether_absolute_, config_.tether.hold_max_s);
  keep(tether_offset_, config_.tether.hold_max_s);
  keep(depth_, config_.rov.depth_hold_max_s);
  keep(rov_heading_true_, config_.rov.heading_hold_max_s);
  keep(rov_heading_magnetic_, config_.rov.heading_hold_max_s);
  keep(attitude_, config_.rov.attitude_hold_max_s);
}

std::array<ChannelStatus, 9> PoseEstimator::channels() const {
  const auto status = [](std::string_view name, const auto& series) {
    ChannelStatus c{name, series.size(), std::nullopt};
    if (const auto* last = series.latest()) c.last_ns = last->t_ns;
    return c;
  };
  return {status("boat_position", boat_position_),
          status("boat_true_heading", boat_true_heading_),
          status("boat_course_over_ground", boat_cog_),
          status("tether_fix", tether_absolute_),
          status("tether_offset", tether_offset_),
          status("depth", depth_),
          status("rov_heading_true", rov_heading_true_),
          status("rov_heading_magnetic", rov_heading_magnetic_),
          status("attitude", attitude_)};
}

std::string_view to_string(HeadingSource s) {
  return kHeadingSourceNames.name(s);
}

std::string_view to_string(UnknownReason r) {
  return kUnknownReasonNames.name(r);
}

double RovState::sigma_m() const {
  return std::hypot(sigma_horizontal_m, sigma_vertical_m);
}

}  // namespace cavemap::mapping::pose
