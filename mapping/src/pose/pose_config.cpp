#include "cavemap/mapping/pose/pose_config.hpp"

#include <nlohmann/json.hpp>

#include "cavemap/protocol/common/config_reader.hpp"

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
  a.lat_deg = node.get_double("lat_deg", 0.0, -90.0, 90.0);
  a.lon_deg = node.get_double("lon_deg", 0.0, -180.0, 180.0);
  a.height_m = node.get_double("height_m", 0.0, -1000.0, 10'000.0);
  a.geoid_known = node.has("height_m");
  a.source = "config";
  node.finish();
  return a;
}

BoatConfig parse_boat(ConfigNode& node) {
  BoatConfig b;
  b.position = node.get_choice("position", "gps", {"gps", "fixed"}) == "gps"
                   ? BoatPositionSource::gps
                   : BoatPositionSource::fixed;
  b.gps_sigma_m = node.get_double("gps_sigma_m", b.gps_sigma_m, 0.0, kMaxSigmaM);
  b.max_hdop = node.get_double("max_hdop", b.max_hdop, 0.5, 100.0);
  b.drift_mps = node.get_double("drift_mps", b.drift_mps, 0.0, 50.0);
  b.hold_max_s = node.get_double("hold_max_s", b.hold_max_s, 0.0, kMaxHoldS);
  b.max_speed_mps = node.get_double("max_speed_mps", b.max_speed_mps, 0.1, 100.0);
  b.true_heading_sigma_deg =
      node.get_double("true_heading_sigma_deg", b.true_heading_sigma_deg, 0.0, 180.0);
  b.cog_sigma_deg = node.get_double("cog_sigma_deg", b.cog_sigma_deg, 0.0, 180.0);
  b.cog_min_speed_mps = node.get_double("cog_min_speed_mps", b.cog_min_speed_mps, 0.0, 100.0);
  b.heading_deg = node.get_optional_double("heading_deg", 0.0, 360.0);
  b.fixed_heading_sigma_deg =
      node.get_double("fixed_heading_sigma_deg", b.fixed_heading_sigma_deg, 0.0, 180.0);
  b.turn_rate_dps = node.get_double("turn_rate_dps", b.turn_rate_dps, 0.0, 360.0);
  b.heading_hold_max_s =
      node.get_double("heading_hold_max_s", b.heading_hold_max_s, 0.0, kMaxHoldS);
  b.lever_arm_forward_m = node.get_double("lever_arm_forward_m", 0.0, -100.0, 100.0);
  b.lever_arm_starboard_m = node.get_double("lever_arm_starboard_m", 0.0, -100.0, 100.0);
  node.finish();
  return b;
}

TetherConfig parse_tether(ConfigNode& node) {
  TetherConfig t;
  const std::string mode = node.get_choice("mode", "detect", {"detect", "absolute", "relative"});
  t.mode = mode == "absolute"   ? TetherMode::absolute
           : mode == "relative" ? TetherMode::relative
                                : TetherMode::detect;
  t.sigma_m = node.get_double("sigma_m", t.sigma_m, 0.0, kMaxSigmaM);
  t.sigma_per_m = node.get_double("sigma_per_m", t.sigma_per_m, 0.0, 10.0);
  t.max_range_m = node.get_double("max_range_m", t.max_range_m, 1.0, 10'000.0);
  t.rov_speed_mps = node.get_double("rov_speed_mps", t.rov_speed_mps, 0.01, 50.0);
  t.hold_max_s = node.get_double("hold_max_s", t.hold_max_s, 0.0, kMaxHoldS);
  node.finish();
  return t;
}

RovConfig parse_rov(ConfigNode& node) {
  RovConfig r;
  r.depth_sigma_m = node.get_double("depth_sigma_m", r.depth_sigma_m, 0.0, 100.0);
  r.min_depth_m = node.get_double("min_depth_m", r.min_depth_m, -100.0, 0.0);
  r.max_depth_m = node.get_double("max_depth_m", r.max_depth_m, 1.0, 11'000.0);
  r.vertical_speed_mps = node.get_double("vertical_speed_mps", r.vertical_speed_mps, 0.01, 50.0);
  r.depth_hold_max_s = node.get_double("depth_hold_max_s", r.depth_hold_max_s, 0.0, kMaxHoldS);
  r.compass_sigma_deg = node.get_double("compass_sigma_deg", r.compass_sigma_deg, 0.0, 180.0);
  r.turn_rate_dps = node.get_double("turn_rate_dps", r.turn_rate_dps, 0.0, 3600.0);
  r.heading_hold_max_s =
      node.get_double("heading_hold_max_s", r.heading_hold_max_s, 0.0, kMaxHoldS);
  r.use_attitude = node.get_bool("use_attitude", r.use_attitude);
  r.attitude_hold_max_s =
      node.get_double("attitude_hold_max_s", r.attitude_hold_max_s, 0.0, kMaxHoldS);
  node.finish();
  return r;
}

LatencyConfig parse_latency(ConfigNode& node) {
  LatencyConfig l;
  l.gps_ms = node.get_double("gps_ms", 0.0, 0.0, kMaxLatencyMs);
  l.tether_ms = node.get_double("tether_ms", 0.0, 0.0, kMaxLatencyMs);
  l.rov_ms = node.get_double("rov_ms", 0.0, 0.0, kMaxLatencyMs);
  l.sonar_ms = node.get_double("sonar_ms", 0.0, 0.0, kMaxLatencyMs);
  node.finish();
  return l;
}

}  // namespace

PoseConfig parse_pose_config(ConfigNode& node) {
  PoseConfig c;
  c.enabled = node.get_bool("enabled", c.enabled);
  c.anchor = parse_anchor(node);
  c.max_wait_ms = node.get_double("max_wait_ms", c.max_wait_ms, 0.0, 60'000.0);
  c.hold_tolerance = node.get_double("hold_tolerance", c.hold_tolerance, 0.0, 10.0);
  c.max_pending_pings = static_cast<std::uint32_t>(
      node.get_int("max_pending_pings", c.max_pending_pings, 1, 1'000'000));
  c.declination_deg = node.get_optional_double("declination_deg", -180.0, 180.0);
  c.declination_sigma_deg =
      node.get_double("declination_sigma_deg", c.declination_sigma_deg, 0.0, 180.0);
  c.declination_unknown_sigma_deg =
      node.get_double("declination_unknown_sigma_deg", c.declination_unknown_sigma_deg, 0.0, 180.0);
  {
    ConfigNode latency = node.child("latency");
    c.latency = parse_latency(latency);
  }
  {
    ConfigNode boat = node.child("boat");
    c.boat = parse_boat(boat);
  }
  {
    ConfigNode tether = node.child("tether");
    c.tether = parse_tether(tether);
  }
  {
    ConfigNode rov = node.child("rov");
    c.rov = parse_rov(rov);
  }
  node.finish();
  return c;
}

}  // namespace cavemap::mapping::pose
