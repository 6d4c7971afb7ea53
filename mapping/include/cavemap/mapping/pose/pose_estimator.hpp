#pragma once
// The pose estimator: turns the records the drivers publish (boat GPS, tether, ROV telemetry)
// into the ROV's state at any time (docs/pose.md).
//
// Every measurement becomes a sample in a time series, on its source's receive time less the
// configured latency. state_at(t) reads every series at t by the rule in sample_series.hpp and
// combines them: boat position and heading, tether (absolute or relative, rotated to true
// north, plus the lever arm), depth, compass heading with declination, attitude if any.
// Records that are out of order, duplicated, not finite or impossible are rejected with a
// count and a (rate-limited) log line, and never become samples.
//
// No clock, no I/O, no threads: the caller feeds records in arrival order (cavemapd from the
// bus, `cavemap map` from a log) and asks for states.

#include <array>
#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <string_view>

#include <spdlog/logger.h>
#include <tl/expected.hpp>

#include "cavemap/mapping/pose/local_frame.hpp"
#include "cavemap/mapping/pose/pose_config.hpp"
#include "cavemap/mapping/pose/rov_state.hpp"
#include "cavemap/mapping/pose/sample_series.hpp"
#include "cavemap/protocol/common/enum_names.hpp"
#include "cavemap/protocol/records.hpp"

namespace cavemap::mapping::pose {

// The device roles the estimator listens to (docs/config.md; the bus carries the device name).
enum class Source : std::uint8_t { gps, tether, rov, sonar, count_ };
inline constexpr EnumNames<Source, 4> kSourceNames{{{
    {Source::gps, "gps"},
    {Source::tether, "tether"},
    {Source::rov, "rov"},
    {Source::sonar, "sonar"},
}}};
[[nodiscard]] std::string_view to_string(Source s);
[[nodiscard]] std::optional<Source> source_of_device(std::string_view device);
inline constexpr std::size_t kSourceCount = static_cast<std::size_t>(Source::count_);
static_assert(kSourceNames.names_each_value_once(kSourceCount));

enum class Rejection : std::uint8_t {
  bad_time,      // a receive time no clock gives (negative, or centuries away)
  out_of_order,  // earlier than the last accepted record of its kind
  duplicate,     // the same time as the last accepted record of its kind
  not_finite,    // NaN or infinity in a field
  out_of_range,  // impossible: latitude beyond 90, depth beyond the limits, bearing >= 6400...
  poor_fix,      // HDOP above boat.max_hdop
  jump,          // implies a speed beyond the configured limit
  too_far,       // the tether farther from its base than tether.max_range_m
  wrong_mode,    // a tether record of the other mode (absolute vs relative)
  head_fault,    // a sonar ping with MotErr set: its bearing cannot be trusted
                 // (docs/protocols/seanet.md §15)
  count_,
};
inline constexpr EnumNames<Rejection, 10> kRejectionNames{{{
    {Rejection::bad_time, "bad_time"},
    {Rejection::out_of_order, "out_of_order"},
    {Rejection::duplicate, "duplicate"},
    {Rejection::not_finite, "not_finite"},
    {Rejection::out_of_range, "out_of_range"},
    {Rejection::poor_fix, "poor_fix"},
    {Rejection::jump, "jump"},
    {Rejection::too_far, "too_far"},
    {Rejection::wrong_mode, "wrong_mode"},
    {Rejection::head_fault, "head_fault"},
}}};
static_assert(kRejectionNames.names_each_value_once(static_cast<std::size_t>(Rejection::count_)));
[[nodiscard]] std::string_view to_string(Rejection r);
inline constexpr std::size_t kRejectionCount = static_cast<std::size_t>(Rejection::count_);

struct IngestOutcome {
  enum class Kind : std::uint8_t {
    accepted,  // became (at least one) sample
    ignored,   // not a record the estimator uses
    no_fix,    // a valid record saying there is no solution (GPS no fix, tether "no solution")
    rejected,  // see reason and detail
  };
  Kind kind = Kind::ignored;
  Rejection reason = Rejection::bad_time;  // when rejected
  std::string detail;                      // when rejected: what was wrong, in words
};

struct SourceCounters {
  std::uint64_t accepted = 0;
  std::uint64_t no_fix = 0;
  std::uint64_t ignored = 0;
  std::array<std::uint64_t, kRejectionCount> rejected{};
  [[nodiscard]] std::uint64_t rejected_total() const;
};

// What a status display wants to know about one input channel.
struct ChannelStatus {
  std::string_view name;  // "boat_position", "depth", ...
  std::size_t samples = 0;
  std::optional<std::int64_t> last_ns;  // time of the latest sample
};

class PoseEstimator {
 public:
  explicit PoseEstimator(PoseConfig config);
  ~PoseEstimator();
  PoseEstimator(const PoseEstimator&) = delete;
  PoseEstimator& operator=(const PoseEstimator&) = delete;

  // One record as published by `device`. Records of no use to the estimator are ignored
  // (sonar pings included: RayPlacer takes those).
  IngestOutcome ingest(std::string_view device, const protocol::Record& record);

  // The ROV at t (steady ns, on the same latency-corrected clock as the samples).
  [[nodiscard]] tl::expected<RovState, UnknownReason> state_at(std::int64_t t_ns) const;

  // The local frame, once anchored (configured, or the first good fix).
  [[nodiscard]] const std::optional<LocalFrame>& frame() const { return frame_; }
  // Called once, when the anchor is set from a fix (not for a configured anchor).
  void on_anchor(std::function<void(const GeoAnchor&)> listener);

  // A receive time on the estimator's clock: steady ns less the source's configured latency;
  // nullopt for a time no clock gives.
  [[nodiscard]] std::optional<std::int64_t> corrected_time(Source s,
                                                           const protocol::RxTime& t) const;
  // The latest corrected time of a record from the source that tells a waiting ray what it
  // needs: any tether or ROV record, a GPS fix (valid or not). 0 before the first.
  [[nodiscard]] std::int64_t seen_until(Source s) const { return seen_until_[index(s)]; }
  // Whether a ray must wait for this source before it can be placed (depends on the modes).
  [[nodiscard]] bool ray_needs(Source s) const;
  // The most that holding the source's latest sample until t (instead of interpolating towards
  // its next one) can move a ray `range_m` long at its far end, by the channels' configured
  // growth rates: boat drift, ROV speed, vertical speed and turn rate. Infinite when there is
  // no sample to hold.
  [[nodiscard]] double hold_error_m(Source s, std::int64_t t_ns, double range_m) const;
  [[nodiscard]] TetherMode tether_mode() const { return tether_mode_; }

  [[nodiscard]] const SourceCounters& counters(Source s) const { return counters_[index(s)]; }
  [[nodiscard]] std::array<ChannelStatus, 9> channels() const;
  [[nodiscard]] const PoseConfig& config() const { return config_; }

  // Forgets samples older than t_ns that no query at or after t_ns - hold can need.
  void prune_before(std::int64_t t_ns);

  // Bounds for times: what CLOCK_MONOTONIC can give (about 146 years of uptime).
  static constexpr std::int64_t kMaxTimeNs = std::int64_t{1} << 62;

 private:
  struct EastNorth {
    double east = 0.0;
    double north = 0.0;
  };
  struct Offset {  // a $PKCFR offset, in its own frame
    double n = 0.0;
    double e = 0.0;
    char frame = 'T';
  };
  struct Attitude {
    double pitch_deg = 0.0;
    double roll_deg = 0.0;
  };
  struct Heading {
    double deg = 0.0;
    double sigma_deg = 0.0;
    HeadingSource source = HeadingSource::none;
  };
  struct Declination {
    double deg = 0.0;
    double sigma_deg = 0.0;
    bool known = false;
  };
  // Accepts a sample unless it implies an impossible speed from the last one; three jumps in
  // a row are taken as the truth having moved (a re-initialised tether), not as noise.
  struct JumpGate {
    int consecutive = 0;
    bool passes(double distance, double dt_s, double max_speed, double tolerance);
  };

  static constexpr std::size_t index(Source s) { return static_cast<std::size_t>(s); }

  IngestOutcome on_boat_fix(const protocol::GnssFix& fix, std::int64_t t);
  IngestOutcome on_boat_heading(const protocol::GnssHeading& h, std::int64_t t);
  IngestOutcome on_boat_velocity(const protocol::GnssVelocity& v, std::int64_t t);
  IngestOutcome on_tether_fix(const protocol::GnssFix& fix, std::int64_t t);
  IngestOutcome on_tether_offset(const protocol::TetherOffset& o, std::int64_t t);
  IngestOutcome on_rov(const protocol::RovTelemetry& r, std::int64_t t);
  void add_cog(std::optional<double> course, std::optional<double> speed, std::int64_t t);
  void anchor_at(const protocol::GnssFix& fix, Source from);
  bool choose_tether_mode(TetherMode wanted);

  IngestOutcome reject(Source s, Rejection why, std::string detail);
  IngestOutcome no_fix(Source s, std::string_view what);
  void fix_back(Source s, std::int64_t t, std::string_view what);
  IngestOutcome accept(Source s);
  template <class T>
  [[nodiscard]] std::optional<IngestOutcome> order_check(Source s, const SampleSeries<T>& series,
                                                         std::int64_t t, std::string_view what);
  // A horizontal fix at (east, north) farther from the series' latest than `max_speed_mps` and
  // both sigmas allow (when the latest is at most hold_max_s older): the rejection, naming `what`.
  [[nodiscard]] std::optional<IngestOutcome> jump_check(Source s, JumpGate& gate,
                                                        const SampleSeries<EastNorth>& series,
                                                        EastNorth at, double sigma, std::int64_t t,
                                                        double hold_max_s, double max_speed_mps,
                                                        std::string_view what);

  [[nodiscard]] std::optional<Reading<EastNorth>> boat_at(std::int64_t t) const;
  [[nodiscard]] std::optional<Heading> boat_heading_at(std::int64_t t) const;
  [[nodiscard]] std::optional<Heading> rov_heading_at(std::int64_t t) const;
  [[nodiscard]] Declination declination() const;

  PoseConfig config_;
  std::shared_ptr<spdlog::logger> log_;
  std::optional<LocalFrame> frame_;
  std::function<void(const GeoAnchor&)> anchor_listener_;
  TetherMode tether_mode_;
  std::array<std::int64_t, kSourceCount> seen_until_{};
  std::array<SourceCounters, kSourceCount> counters_{};

  SampleSeries<EastNorth> boat_position_;
  SampleSeries<double> boat_true_heading_;
  SampleSeries<double> boat_cog_;
  SampleSeries<EastNorth> tether_absolute_;
  SampleSeries<Offset> tether_offset_;
  SampleSeries<double> depth_;
  SampleSeries<double> rov_heading_true_;
  SampleSeries<double> rov_heading_magnetic_;
  SampleSeries<Attitude> attitude_;

  JumpGate boat_gate_, tether_gate_, depth_gate_;
  std::optional<protocol::UtcTimeOfDay> last_boat_epoch_;  // GGA and RMC of one fix: one sample
  std::optional<double> gps_magvar_deg_;
  std::int64_t last_rov_t_ = -1;
  // Per source: a "no fix" seen since the last good one (logged once per outage).
  std::array<bool, kSourceCount> lost_{};
  std::array<std::int64_t, kSourceCount> last_good_t_{};  // time of the last good fix
};

}  // namespace cavemap::mapping::pose
