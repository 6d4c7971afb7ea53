#pragma once
// The `pose` section of cavemapd.json (docs/config.md, docs/pose.md): where the pose estimator
// takes each part of the ROV's state from, how uncertain each source is, how fast that
// uncertainty grows without it, and how long a ray may wait for the measurements around it.
//
// Units are in the key names: _m metres, _s seconds, _ms milliseconds, _deg degrees, _mps
// metres per second, _dps degrees per second. Every default is documented in docs/config.md.

#include <cstdint>
#include <optional>

#include "cavemap/mapping/pose/local_frame.hpp"

#include "cavemap/protocol/common/config_keys.hpp"

namespace cavemap::mapping::pose {

enum class BoatPositionSource : std::uint8_t {
  gps,    // the boat GPS ("gps" device)
  fixed,  // the tether's base never moves: a dock, a pool edge, a moored platform
};

enum class TetherMode : std::uint8_t {
  detect,    // from the first tether record: a GGA means absolute, a $PKCFR relative
  absolute,  // the KCF software's GGA of the ROV (docs/protocols/nmea-kcf.md, "KCF Smart Tether")
  relative,  // $PKCFR offsets from the tether's base (docs/protocols/nmea-kcf.md, "$PKCFR", "From
             // boat fix and tether offset to the ROV")
};
inline constexpr EnumNames<TetherMode, 3> kTetherModeNames{{{
    {TetherMode::detect, "detect"},
    {TetherMode::absolute, "absolute"},
    {TetherMode::relative, "relative"},
}}};

struct BoatConfig {
  BoatPositionSource position = BoatPositionSource::gps;
  double gps_sigma_m = 2.5;     // 1 sigma of a fix at HDOP 1 (scaled by the fix's HDOP)
  double max_hdop = 10.0;       // fixes with a worse HDOP are rejected as poor
  double drift_mps = 0.2;       // sigma growth away from a fix (a drifting boat)
  double hold_max_s = 120.0;    // GPS lost: hold the last position this long, then unknown
  double max_speed_mps = 10.0;  // a fix implying more is a jump (rejected)
  // Heading, in order of preference: true heading (HDT/ATT), course over ground while moving,
  // a configured value.
  double true_heading_sigma_deg = 1.0;
  double cog_sigma_deg = 10.0;  // COG is not heading: current and leeway crab the boat
  double cog_min_speed_mps = 0.5;
  std::optional<double> heading_deg;  // the fallback; none = heading unknown without GPS ones
  double fixed_heading_sigma_deg = 30.0;
  double turn_rate_dps = 2.0;        // heading sigma growth away from a heading sample
  double heading_hold_max_s = 60.0;  // a true heading or COG is held this long
  // From the GPS antenna to the tether's base (where it leaves the boat), boat axes.
  double lever_arm_forward_m = 0.0;
  double lever_arm_starboard_m = 0.0;
};

struct TetherConfig {
  TetherMode mode = TetherMode::detect;
  double sigma_m =
      1.5;  // KCF: "better than 5-foot" (docs/protocols/nmea-kcf.md, "KCF Smart Tether")
  double sigma_per_m = 0.05;   // added per metre from the base (the thesis's long excursions)
  double max_range_m = 200.0;  // an offset or fix farther from the base is rejected
  double rov_speed_mps = 1.5;  // sigma growth away from a sample; jumps beyond are rejected
  double hold_max_s = 2.0;
};

struct RovConfig {
  double depth_sigma_m =
      0.1;  // the Pro III reports 0.1 m steps (docs/protocols/videoray.md, "Pro III")
  double min_depth_m = -2.0;        // shallower is impossible (a sensor zeroed in air reads ~0)
  double max_depth_m = 400.0;       // deeper is impossible (the Pro 4 is rated to 305 m)
  double vertical_speed_mps = 1.0;  // depth sigma growth; faster depth changes are jumps
  double depth_hold_max_s = 2.0;
  double compass_sigma_deg = 3.0;
  double turn_rate_dps = 30.0;  // ROV heading sigma growth away from a sample
  double heading_hold_max_s = 2.0;
  bool use_attitude = true;  // use telemetry pitch and roll when present; else level
  double attitude_hold_max_s = 2.0;
};

struct LatencyConfig {  // subtracted from each source's receive time (docs/pose.md)
  double gps_ms = 0.0;
  double tether_ms = 0.0;
  double rov_ms = 0.0;
  double sonar_ms = 0.0;
};

struct PoseConfig {
  bool enabled = true;
  std::optional<GeoAnchor> anchor;  // a fixed site origin; none = the first good fix
  double max_wait_ms = 1500.0;      // a ray waits at most this for the measurements after it
  // A ray waits for a source's next sample only while holding its latest one could grow the
  // ray's error at its far end by more than this fraction (0: wait for every source).
  double hold_tolerance = 0.1;
  std::uint32_t max_pending_pings = 4096;  // beyond: the oldest is placed at once
  LatencyConfig latency;
  // Magnetic declination, east positive: for the ROV compass (when its driver did not give a
  // true heading) and tether offsets in frame M. None: the GPS's magnetic variation (RMC).
  std::optional<double> declination_deg;
  double declination_sigma_deg = 1.0;
  double declination_unknown_sigma_deg =
      15.0;  // neither configured nor from the GPS: 0, this unsure
  BoatConfig boat;
  TetherConfig tether;
  RovConfig rov;
};

// Reads the `pose` object; throws protocol::ConfigError naming the key (as every config section).
[[nodiscard]] PoseConfig parse_pose_config(protocol::ConfigNode& node);
// The section's keys and defaults ("boat.gps_sigma_m"), for the docs and sample check.
[[nodiscard]] protocol::KeyDefaults pose_defaults();

}  // namespace cavemap::mapping::pose
