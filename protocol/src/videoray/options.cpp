#include "cavemap/protocol/videoray/options.hpp"

#include <fmt/format.h>
#include <nlohmann/json.hpp>

namespace cavemap::protocol::videoray {
namespace {

// Declination anywhere on Earth stays within ±180°; a larger value is a typo.
constexpr double kMaxDeclination = 180.0;
// The node ID of one device: not 0, no multicast bit (0x80), no relay bit (0x40)
// (docs/protocols/videoray.md, "Frame").
constexpr std::int64_t kMaxSingleNode = 0x3F;

}  // namespace

double read_water_density(ConfigNode& node, double fallback) {
  const nlohmann::json* v = node.raw("water");
  if (v == nullptr) return fallback;
  if (v->is_string()) {
    const auto s = v->get<std::string>();
    if (s == "fresh") return kFreshWaterDensity;
    if (s == "salt") return kSeaWaterDensity;
    node.fail("water", fmt::format("\"{}\" is not \"fresh\", \"salt\" or a density in kg/m³", s));
  }
  if (!v->is_number()) {
    node.fail("water", fmt::format("expected \"fresh\", \"salt\" or a number, got {}", v->dump()));
  }
  return node.get_double("water", fallback, kMinWaterDensity, kMaxWaterDensity);
}

Pro3Options read_pro3_options(ConfigNode& node) {
  Pro3Options o;
  o.depth_zero_count = node.get_double("depth_zero_count", o.depth_zero_count, -1023.0, 1023.0);
  o.depth_mbar_per_count =
      node.get_double("depth_mbar_per_count", o.depth_mbar_per_count, 0.01, 1000.0);
  o.water_density = read_water_density(node, o.water_density);
  o.heading_mirror = node.get_bool("heading_mirror", o.heading_mirror);
  o.heading_offset_deg = node.get_double("heading_offset_deg", o.heading_offset_deg, 0.0, 360.0);
  o.declination_deg =
      node.get_optional_double("declination_deg", -kMaxDeclination, kMaxDeclination);
  o.max_depth_step_m = node.get_double("max_depth_step_m", o.max_depth_step_m, 0.0, 1000.0);
  o.max_depth_rate_mps = node.get_double("max_depth_rate_mps", o.max_depth_rate_mps, 0.0, 100.0);
  o.max_heading_step_deg =
      node.get_double("max_heading_step_deg", o.max_heading_step_deg, 0.0, 180.0);
  o.max_turn_rate_dps = node.get_double("max_turn_rate_dps", o.max_turn_rate_dps, 0.0, 3600.0);
  return o;
}

Pro4Options read_pro4_options(ConfigNode& node) {
  Pro4Options o;
  o.node = static_cast<std::uint8_t>(node.get_int("node", o.node, 1, kMaxSingleNode));
  o.attitude_scale = node.get_choice("heading_scale", "deg10", {"deg10", "deg"}) == "deg"
                         ? AngleScale::degrees
                         : AngleScale::tenths;
  o.surface_pressure_mbar =
      node.get_double("surface_pressure_mbar", o.surface_pressure_mbar, 500.0, 1100.0);
  o.water_density = read_water_density(node, o.water_density);
  o.declination_deg =
      node.get_optional_double("declination_deg", -kMaxDeclination, kMaxDeclination);
  return o;
}

}  // namespace cavemap::protocol::videoray
