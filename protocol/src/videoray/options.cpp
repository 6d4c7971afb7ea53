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

namespace {

constexpr EnumNames<AngleScale, 2> kAngleScaleNames{{{
    {AngleScale::tenths, "deg10"},
    {AngleScale::degrees, "deg"},
}}};

// "water": its default as the file writes it ("salt", "fresh" or the density).
template <class O>
ConfigKey<O> water_key() {
  return custom<O>(
      "water",
      [](ConfigNode& n, O& o) { o.water_density = read_water_density(n, o.water_density); },
      [](const O& o) {
        return o.water_density == kSeaWaterDensity     ? nlohmann::json("salt")
               : o.water_density == kFreshWaterDensity ? nlohmann::json("fresh")
                                                       : nlohmann::json(o.water_density);
      });
}

}  // namespace

const ConfigKeys<Pro3Options>& pro3_keys() {
  using O = Pro3Options;
  static const ConfigKeys<O> keys = {
      key("depth_zero_count", &O::depth_zero_count, -1023.0, 1023.0),
      key("depth_mbar_per_count", &O::depth_mbar_per_count, 0.01, 1000.0),
      water_key<O>(),
      key("heading_mirror", &O::heading_mirror),
      key("heading_offset_deg", &O::heading_offset_deg, 0.0, 360.0),
      key("declination_deg", &O::declination_deg, -kMaxDeclination, kMaxDeclination),
      key("max_depth_step_m", &O::max_depth_step_m, 0.0, 1000.0),
      key("max_depth_rate_mps", &O::max_depth_rate_mps, 0.0, 100.0),
      key("max_heading_step_deg", &O::max_heading_step_deg, 0.0, 180.0),
      key("max_turn_rate_dps", &O::max_turn_rate_dps, 0.0, 3600.0),
  };
  return keys;
}

const ConfigKeys<Pro4Options>& pro4_keys() {
  using O = Pro4Options;
  static const ConfigKeys<O> keys = {
      key("node", &O::node, std::int64_t{1}, kMaxSingleNode),
      key("heading_scale", &O::attitude_scale, kAngleScaleNames),
      key("surface_pressure_mbar", &O::surface_pressure_mbar, 500.0, 1100.0),
      water_key<O>(),
      key("declination_deg", &O::declination_deg, -kMaxDeclination, kMaxDeclination),
  };
  return keys;
}

Pro3Options read_pro3_options(ConfigNode& node) {
  Pro3Options o;
  read_keys(node, pro3_keys(), o);
  return o;
}

Pro4Options read_pro4_options(ConfigNode& node) {
  Pro4Options o;
  read_keys(node, pro4_keys(), o);
  return o;
}

}  // namespace cavemap::protocol::videoray
