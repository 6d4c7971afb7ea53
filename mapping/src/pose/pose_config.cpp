#include "cavemap/mapping/pose/pose_config.hpp"

#include <nlohmann/json.hpp>

#include "cavemap/protocol/common/config_keys.hpp"
#include "cavemap/protocol/common/config_reader.hpp"
#include "cavemap/protocol/common/enum_names.hpp"

namespace cavemap::mapping::pose {
namespace {

using protocol::ConfigNode;

// Bounds that only keep nonsense out; the defaults and their reasons are in pose_config.hpp.
constexpr double kMaxSigmaM = 1000.0;
constexpr double kMaxHoldS = 86400.0;
constexpr double kMaxLatencyMs = 10'000.0;

std::optional<GeoAnchor> parse_anchor(ConfigNode& parent) {
  const nlohmann::json* raw = parent.raw("anchor");
  if (raw == nullptr || raw->is_null()) return std::nullopt;
  ConfigNode node(*raw, parent.key_path("anchor"));
  for (const char* key : {"lat_deg", "lon_deg"}) {
    if (!node.has(key)) node.fail(key, "required (the site origin's WGS84 position)");
  }
  GeoAnchor a;
  a.lat_deg = node.get_double("lat_deg", a.lat_deg, -90.0, 90.0);
  a.lon_deg = node.get_double("lon_deg", a.lon_deg, -180.0, 180.0);
  a.height_m = node.get_double("height_m", a.height_m, -1000.0, 10'000.0);
  a.geoid_known = node.has("height_m");
  a.source = "config";
  node.finish();
  return a;
}

using protocol::ConfigKeys;
using protocol::key;

constexpr EnumNames<BoatPositionSource, 2> kBoatPositionNames{{{
    {BoatPositionSource::gps, "gps"},
    {BoatPositionSource::fixed, "fixed"},
}}};

const ConfigKeys<BoatConfig>& boat_keys() {
  using B = BoatConfig;
  static const ConfigKeys<B> keys = {
      key("position", &B::position, kBoatPositionNames),
      key("gps_sigma_m", &B::gps_sigma_m, 0.0, kMaxSigmaM),
      key("max_hdop", &B::max_hdop, 0.5, 100.0),
      key("drift_mps", &B::drift_mps, 0.0, 50.0),
      key("hold_max_s", &B::hold_max_s, 0.0, kMaxHoldS),
      key("max_speed_mps", &B::max_speed_mps, 0.1, 100.0),
      key("true_heading_sigma_deg", &B::true_heading_sigma_deg, 0.0, 180.0),
      key("cog_sigma_deg", &B::cog_sigma_deg, 0.0, 180.0),
      key("cog_min_speed_mps", &B::cog_min_speed_mps, 0.0, 100.0),
      key("heading_deg", &B::heading_deg, 0.0, 360.0),
      key("fixed_heading_sigma_deg", &B::fixed_heading_sigma_deg, 0.0, 180.0),
      key("turn_rate_dps", &B::turn_rate_dps, 0.0, 360.0),
      key("heading_hold_max_s", &B::heading_hold_max_s, 0.0, kMaxHoldS),
      key("lever_arm_forward_m", &B::lever_arm_forward_m, -100.0, 100.0),
      key("lever_arm_starboard_m", &B::lever_arm_starboard_m, -100.0, 100.0),
  };
  return keys;
}

const ConfigKeys<TetherConfig>& tether_keys() {
  using T = TetherConfig;
  static const ConfigKeys<T> keys = {
      key("mode", &T::mode, kTetherModeNames),
      key("sigma_m", &T::sigma_m, 0.0, kMaxSigmaM),
      key("sigma_per_m", &T::sigma_per_m, 0.0, 10.0),
      key("max_range_m", &T::max_range_m, 1.0, 10'000.0),
      key("rov_speed_mps", &T::rov_speed_mps, 0.01, 50.0),
      key("hold_max_s", &T::hold_max_s, 0.0, kMaxHoldS),
  };
  return keys;
}

const ConfigKeys<RovConfig>& rov_keys() {
  using R = RovConfig;
  static const ConfigKeys<R> keys = {
      key("depth_sigma_m", &R::depth_sigma_m, 0.0, 100.0),
      key("min_depth_m", &R::min_depth_m, -100.0, 0.0),
      key("max_depth_m", &R::max_depth_m, 1.0, 11'000.0),
      key("vertical_speed_mps", &R::vertical_speed_mps, 0.01, 50.0),
      key("depth_hold_max_s", &R::depth_hold_max_s, 0.0, kMaxHoldS),
      key("compass_sigma_deg", &R::compass_sigma_deg, 0.0, 180.0),
      key("turn_rate_dps", &R::turn_rate_dps, 0.0, 3600.0),
      key("heading_hold_max_s", &R::heading_hold_max_s, 0.0, kMaxHoldS),
      key("use_attitude", &R::use_attitude),
      key("attitude_hold_max_s", &R::attitude_hold_max_s, 0.0, kMaxHoldS),
  };
  return keys;
}

const ConfigKeys<LatencyConfig>& latency_keys() {
  using L = LatencyConfig;
  static const ConfigKeys<L> keys = {
      key("gps_ms", &L::gps_ms, 0.0, kMaxLatencyMs),
      key("tether_ms", &L::tether_ms, 0.0, kMaxLatencyMs),
      key("rov_ms", &L::rov_ms, 0.0, kMaxLatencyMs),
      key("sonar_ms", &L::sonar_ms, 0.0, kMaxLatencyMs),
  };
  return keys;
}

const ConfigKeys<PoseConfig>& pose_keys() {
  using P = PoseConfig;
  static const ConfigKeys<P> keys = {
      key("enabled", &P::enabled),
      protocol::custom<P>(
          "anchor", [](ConfigNode& node, P& c) { c.anchor = parse_anchor(node); },
          [](const P& c) {
            return c.anchor ? nlohmann::json{{"lat_deg", c.anchor->lat_deg},
                                             {"lon_deg", c.anchor->lon_deg},
                                             {"height_m", c.anchor->height_m}}
                            : nlohmann::json(nullptr);
          }),
      key("max_wait_ms", &P::max_wait_ms, 0.0, 60'000.0),
      key("hold_tolerance", &P::hold_tolerance, 0.0, 10.0),
      key("max_pending_pings", &P::max_pending_pings, 1, 1'000'000),
      key("declination_deg", &P::declination_deg, -180.0, 180.0),
      key("declination_sigma_deg", &P::declination_sigma_deg, 0.0, 180.0),
      key("declination_unknown_sigma_deg", &P::declination_unknown_sigma_deg, 0.0, 180.0),
  };
  return keys;
}

template <class S>
S read_section(ConfigNode& node, const ConfigKeys<S>& keys) {
  S s;
  read_keys(node, keys, s);
  node.finish();
  return s;
}

}  // namespace

PoseConfig parse_pose_config(ConfigNode& node) {
  PoseConfig c;
  read_keys(node, pose_keys(), c);
  {
    ConfigNode latency = node.child("latency");
    c.latency = read_section(latency, latency_keys());
  }
  {
    ConfigNode boat = node.child("boat");
    c.boat = read_section(boat, boat_keys());
  }
  {
    ConfigNode tether = node.child("tether");
    c.tether = read_section(tether, tether_keys());
  }
  {
    ConfigNode rov = node.child("rov");
    c.rov = read_section(rov, rov_keys());
  }
  node.finish();
  return c;
}

protocol::KeyDefaults pose_defaults() {
  protocol::KeyDefaults out;
  add_defaults(out, "", pose_keys());
  add_defaults(out, "latency.", latency_keys());
  add_defaults(out, "boat.", boat_keys());
  add_defaults(out, "tether.", tether_keys());
  add_defaults(out, "rov.", rov_keys());
  return out;
}

}  // namespace cavemap::mapping::pose
