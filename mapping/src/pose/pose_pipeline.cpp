#include "cavemap/mapping/pose/pose_pipeline.hpp"

#include <algorithm>
#include <cmath>
#include <utility>

#include <fmt/format.h>

#include "cavemap/mapping/head_geometry.hpp"
#include "cavemap/mapping/pose/angles.hpp"
#include "cavemap/protocol/common/log.hpp"

namespace cavemap::mapping::pose {
namespace {

constexpr int kPlaced = -1;

std::int64_t ms_to_ns(double ms) {
  return static_cast<std::int64_t>(std::llround(ms * 1e6));
}

}  // namespace

std::uint64_t RayCounters::unknown_total() const {
  std::uint64_t n = 0;
  for (std::uint64_t u : unknown) n += u;
  return n;
}

PosePipeline::PosePipeline(PoseConfig config)
    : estimator_(std::move(config)),
      log_(log::get("pose")),
      max_wait_ns_(ms_to_ns(estimator_.config().max_wait_ms)),
      hold_tolerance_(estimator_.config().hold_tolerance),
      sonar_latency_ns_(ms_to_ns(estimator_.config().latency.sonar_ms)) {}

PosePipeline::~PosePipeline() = default;

void PosePipeline::add_ray_sink(RaySink sink) {
  sinks_.push_back(std::move(sink));
}

tl::expected<RovState, UnknownReason> PosePipeline::state_now() const {
  return estimator_.state_at(now_);
}

IngestOutcome PosePipeline::ingest(std::string_view device, const protocol::Record& record) {
  const protocol::RxTime rx = protocol::record_time(record);
  if (rx.steady_ns >= 0 && rx.steady_ns <= PoseEstimator::kMaxTimeNs && rx.steady_ns > now_) {
    // Time moved on: the rays whose wait ran out by now leave first, with what arrived before
    // this record, exactly as a timer tick at this time would have placed them. So a waited-out
    // ray sees the records received before its deadline, whenever the caller's clock ticks.
    now_ = rx.steady_ns;
    drain(false);
  }
  IngestOutcome outcome;
  if (device == to_string(Source::sonar)) {
    const auto* ping = std::get_if<protocol::SonarPing>(&record);
    if (ping == nullptr) {
      ++sonar_.ignored;
      return {};
    }
    outcome = on_ping(*ping);
  } else {
    outcome = estimator_.ingest(device, record);
  }
  drain(false);
  return outcome;
}

void PosePipeline::advance(std::int64_t now_ns) {
  now_ = std::max(now_, std::clamp<std::int64_t>(now_ns, 0, PoseEstimator::kMaxTimeNs));
  drain(false);
}

void PosePipeline::flush() {
  drain(true);
}

IngestOutcome PosePipeline::reject_ping(Rejection why, std::string detail) {
  const std::uint64_t n = ++sonar_.rejected[static_cast<std::size_t>(why)];
  if (n <= kRejectionsLoggedInFull || n % kRejectionLogEvery == 0) {
    log_->warn("sonar ping rejected ({}): {}{}", to_string(why), detail,
               n > kRejectionsLoggedInFull ? fmt::format(" [{} so far]", n) : std::string());
  }
  return {IngestOutcome::Kind::rejected, why, std::move(detail)};
}

IngestOutcome PosePipeline::on_ping(const protocol::SonarPing& ping) {
  const auto t = estimator_.corrected_time(Source::sonar, ping.time);
  if (!t) {
    return reject_ping(
        Rejection::bad_time,
        fmt::format("receive time {} ns is not a monotonic clock's", ping.time.steady_ns));
  }
  if (*t < last_ping_t_) {
    return reject_ping(Rejection::out_of_order,
                       fmt::format("ping {:.3f} s older than the previous one",
                                   static_cast<double>(last_ping_t_ - *t) * 1e-9));
  }
  // A ping at the previous one's receive time is the next frame of the same read (the laptop
  // read two at once): a ping of its own, placed with the state at that time, never dropped.
  if ((ping.head_status & protocol::SonarPing::kStatusMotErr) != 0) {
    return reject_ping(Rejection::head_fault,
                       "the head reports a motor error (MotErr): the bearing is not to be trusted");
  }
  if (ping.bearing >= protocol::seanet::kBearingUnitsPerTurn) {
    return reject_ping(Rejection::out_of_range,
                       fmt::format("bearing {} beyond 0..{}", ping.bearing,
                                   protocol::seanet::kBearingUnitsPerTurn - 1));
  }
  if (!std::isfinite(ping.bin_length_m)) {
    return reject_ping(Rejection::not_finite, fmt::format("bin length {}", ping.bin_length_m));
  }
  if (ping.bin_length_m <= 0.0 || ping.bin_length_m > kMaxBinLengthM) {
    return reject_ping(Rejection::out_of_range, fmt::format("bin length {} m outside (0, {}]",
                                                            ping.bin_length_m, kMaxBinLengthM));
  }
  if (ping.intensities.empty()) return reject_ping(Rejection::out_of_range, "a ping with no bins");
  const protocol::SonarMounting& m = ping.mounting;
  for (double v :
       {m.offset_forward_m, m.offset_starboard_m, m.offset_down_m, m.bearing_offset_deg}) {
    if (!std::isfinite(v)) {
      return reject_ping(Rejection::not_finite, fmt::format("mounting value {}", v));
    }
  }
  if (std::max({std::abs(m.offset_forward_m), std::abs(m.offset_starboard_m),
                std::abs(m.offset_down_m)}) > kMaxMountingOffsetM ||
      std::abs(m.bearing_offset_deg) > 360.0 ||
      m.orientation > protocol::SonarOrientation::vertical_fore_aft) {
    return reject_ping(
        Rejection::out_of_range,
        fmt::format("mounting offsets ({}, {}, {}) m beyond {} m, bearing offset "
                    "{}° beyond ±360 or orientation {} unknown",
                    m.offset_forward_m, m.offset_starboard_m, m.offset_down_m, kMaxMountingOffsetM,
                    m.bearing_offset_deg, static_cast<int>(m.orientation)));
  }
  last_ping_t_ = *t;
  ++sonar_.accepted;
  ++rays_.pings;
  pending_.push_back({*t, static_cast<double>(ping.intensities.size()) * ping.bin_length_m, ping});
  return {IngestOutcome::Kind::accepted, Rejection::bad_time, {}};
}

// How far holding may move the ray's far end: the motion during a hold is independent of the
// measurements' errors, so it adds in quadrature to the ray's error E there (position sigma,
// and the heading's sigma across the range); growing E by at most the fraction f allows
// E * sqrt((1 + f)^2 - 1). An unknown state allows none.
double PosePipeline::hold_budget_m(const Pending& p) const {
  const auto state = estimator_.state_at(p.t_ns);
  if (!state) return 0.0;
  const double error =
      std::hypot(state->sigma_m(), deg_to_rad(state->sigma_heading_deg) * p.range_m);
  return error * std::sqrt((1.0 + hold_tolerance_) * (1.0 + hold_tolerance_) - 1.0);
}

bool PosePipeline::ready(const Pending& p, std::array<bool, kSourceCount>& held) const {
  std::optional<double> budget;  // only computed when a source has not caught up
  held.fill(false);
  for (std::size_t i = 0; i < kSourceCount; ++i) {
    const auto s = static_cast<Source>(i);
    if (!estimator_.ray_needs(s) || estimator_.seen_until(s) >= p.t_ns) continue;
    if (hold_tolerance_ <= 0.0) return false;
    if (!budget) budget = hold_budget_m(p);
    // Also false for a NaN (a zero rate times no sample at all): then the ray waits.
    if (!(estimator_.hold_error_m(s, p.t_ns, p.range_m) <= *budget)) return false;
    held[i] = true;
  }
  return true;
}

void PosePipeline::drain(bool force_all) {
  std::array<bool, kSourceCount> held{};
  while (!pending_.empty()) {
    Pending& p = pending_.front();
    const bool is_ready = ready(p, held);
    const bool waited_out = now_ - p.t_ns >= max_wait_ns_;
    const bool overflow = pending_.size() > estimator_.config().max_pending_pings;
    if (!is_ready && !waited_out && !overflow && !force_all) break;
    if (!is_ready) {
      if (waited_out) {
        ++rays_.waited_out;
      } else {
        ++rays_.forced;
      }
    } else {
      for (std::size_t i = 0; i < kSourceCount; ++i) rays_.held[i] += held[i] ? 1U : 0U;
    }
    waits_.add(static_cast<double>(now_ - p.t_ns) * 1e-6);
    place(p);
    pending_.pop_front();
  }
  // Keep what a ping still to come could need: it cannot be older than the oldest waiting
  // one, or (none waiting) than now less the wait and the sonar's latency.
  const std::int64_t oldest =
      pending_.empty() ? now_ - max_wait_ns_ - sonar_latency_ns_ : pending_.front().t_ns;
  estimator_.prune_before(oldest);
}

void PosePipeline::place(Pending& p) {
  const auto state = estimator_.state_at(p.t_ns);
  if (!state) {
    const auto reason = static_cast<std::size_t>(state.error());
    ++rays_.unknown[reason];
    if (last_outcome_ != static_cast<int>(reason)) {
      log_->warn("rays not placed: {} (pose unknown at the ping's time)", to_string(state.error()));
    }
    last_outcome_ = static_cast<int>(reason);
    return;
  }
  if (last_outcome_ != kPlaced) {
    log_->info("rays placed{}", rays_.placed == 0 ? " (first ray)" : " again");
  }
  last_outcome_ = kPlaced;
  const Beam g =
      beam_of(BodyPose{state->position, state->heading_deg, state->pitch_deg, state->roll_deg},
              p.ping.mounting, p.ping.bearing);
  PlacedRay ray;
  ray.time_ns = p.ping.time.utc_ns;
  ray.origin = g.origin;
  ray.direction = g.direction;
  ray.plane_normal = g.plane_normal;
  ray.bin_length_m = p.ping.bin_length_m;
  ray.intensities = std::move(p.ping.intensities);
  ray.sigma_m = state->sigma_m();
  ray.water_surface_z = 0.0;  // the local frame's z = 0 is the sea surface (docs/pose.md)
  ++rays_.placed;
  last_placed_ = *state;
  for (const RaySink& sink : sinks_) sink(ray);
}

}  // namespace cavemap::mapping::pose
