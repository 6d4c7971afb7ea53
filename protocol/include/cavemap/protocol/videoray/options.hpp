#pragma once
// Decoder settings for the VideoRay links, read from the same keys as the device's config
// section (devices.rov), so that `cavemap decode --options` and cavemapd agree. docs/rov.md
// explains each choice; docs/config.md lists every key with its default.

#include <cstdint>
#include <optional>

#include "cavemap/protocol/common/config_keys.hpp"
#include "cavemap/protocol/common/config_reader.hpp"
#include "cavemap/protocol/videoray/units.hpp"

namespace cavemap::protocol::videoray {

// Pro III (docs/protocols/videoray.md, "Pro III"): a 10-bit pressure count and a whole-degree
// compass, no checksum.
struct Pro3Options {
  // Linear calibration, raw count -> gauge pressure: (raw - zero_count) * mbar_per_count.
  // The default gives the thesis's 0.1 m steps in sea water (10.05 mbar ≈ 0.1 m at 1025 kg/m³).
  double depth_zero_count = 0.0;
  double depth_mbar_per_count = 10.05;
  double water_density = kSeaWaterDensity;
  // Heading: mirrored, (offset - raw) mod 360 (LABUST's correction with offset 270), or
  // not mirrored, (raw + offset) mod 360.
  bool heading_mirror = true;
  double heading_offset_deg = 270.0;
  // East positive. Absent: the driver uses the GPS's magnetic variation when it has one.
  std::optional<double> declination_deg;
  // Plausibility: a reply further from the last accepted one than step + rate * dt is rejected
  // and counted (docs/protocols/videoray.md, "Pro III", "Framing without a checksum", step 4).
  double max_depth_step_m = 1.0;
  double max_depth_rate_mps = 2.0;
  double max_heading_step_deg = 30.0;
  double max_turn_rate_dps = 180.0;
};

enum class AngleScale : std::uint8_t {
  degrees,  // "deg": the register holds whole degrees (LABUST's VR4Details, the sample's structs)
  tenths,   // "deg10": degrees × 10 (PRO4_CSR_memory_map.xls, RobustFieldAutonomyLab)
};

// Pro 4 (docs/protocols/videoray.md, "Pro 4"): CSR registers over the PRO4 protocol.
struct Pro4Options {
  std::uint8_t node = 1;                           // the ROV's network ID
  AngleScale attitude_scale = AngleScale::tenths;  // key "heading_scale"; heading, pitch, roll
  double surface_pressure_mbar = kStandardAtmosphereMbar;  // CSR 0x66 is absolute pressure
  double water_density = kSeaWaterDensity;
  std::optional<double> declination_deg;
};

// The decoders' keys (docs/config.md marks them *decoder*), defaults from the structs.
[[nodiscard]] const ConfigKeys<Pro3Options>& pro3_keys();
[[nodiscard]] const ConfigKeys<Pro4Options>& pro4_keys();

// Each reads its keys (and marks them used); the caller calls finish() on the node.
// Throw ConfigError naming the key.
[[nodiscard]] Pro3Options read_pro3_options(ConfigNode& node);
[[nodiscard]] Pro4Options read_pro4_options(ConfigNode& node);

// "water": "fresh" (1000 kg/m³), "salt" (1025 kg/m³), or a density in kg/m³.
[[nodiscard]] double read_water_density(ConfigNode& node, double fallback);

}  // namespace cavemap::protocol::videoray
