#pragma once
// ROV telemetry from the VideoRay link (docs/protocols/videoray.md): depth and heading, plus
// attitude and water temperature where the protocol has them.

#include <cstdint>
#include <optional>
#include <string>

#include "cavemap/protocol/common/rx_time.hpp"

namespace cavemap::protocol {

struct RovTelemetry {
  RxTime time;
  std::string source;                      // "pro3", "pro4", "cockpit"
  std::optional<double> heading_mag_deg;   // compass heading, magnetic, 0..360
  std::optional<double> heading_true_deg;  // with declination applied (driver), if known
  std::optional<double> declination_deg;   // what was applied: configured, or the GPS's
  std::optional<double> depth_m;           // positive down
  std::optional<double> pitch_deg;
  std::optional<double> roll_deg;
  std::optional<double> water_temp_c;
  std::optional<std::int32_t> raw_heading;  // as on the wire, for calibration and diagnosis
  std::optional<std::int32_t> raw_depth;    // Pro III: 10-bit count; Pro 4: pressure in mbar
};

}  // namespace cavemap::protocol
