#pragma once
// Units shared by the VideoRay decoders: water density, pressure to depth, compass angles.
// docs/protocols/videoray.md, "Depth" and "Scaling caveats".

#include <cmath>
#include <optional>

namespace cavemap::protocol::videoray {

// Standard gravity (CGPM 1901), m/s².
inline constexpr double kStandardGravity = 9.80665;
// Fresh water gives 98.07 mbar per metre, sea water (1025 kg/m³) about 100.5
// (docs/protocols/videoray.md, "Scaling caveats").
inline constexpr double kFreshWaterDensity = 1000.0;
inline constexpr double kSeaWaterDensity = 1025.0;
// Accepted range for a configured density: warm fresh water to dense brine.
inline constexpr double kMinWaterDensity = 990.0;
inline constexpr double kMaxWaterDensity = 1100.0;
inline constexpr double kPascalPerMillibar = 100.0;
// One standard atmosphere: the default surface pressure for the Pro 4's absolute pressure.
inline constexpr double kStandardAtmosphereMbar = 1013.25;

// Gauge pressure (above the surface) to depth below the surface, in metres.
[[nodiscard]] inline double depth_from_gauge_mbar(double gauge_mbar, double density_kg_m3) {
  return gauge_mbar * kPascalPerMillibar / (density_kg_m3 * kStandardGravity);
}
[[nodiscard]] inline double gauge_mbar_from_depth(double depth_m, double density_kg_m3) {
  return depth_m * density_kg_m3 * kStandardGravity / kPascalPerMillibar;
}

// Any angle into [0, 360).
[[nodiscard]] inline double wrap_360(double deg) {
  double w = std::fmod(deg, 360.0);
  if (w < 0.0) w += 360.0;
  return w >= 360.0 ? 0.0 : w;
}

// The smallest signed difference b - a, in (-180, 180].
[[nodiscard]] inline double angle_difference(double a, double b) {
  double d = wrap_360(b - a);
  return d > 180.0 ? d - 360.0 : d;
}

// Magnetic compass heading to true heading: declination is east positive (true = magnetic +
// declination), as NMEA's magnetic variation (docs/protocols/nmea-kcf.md, "The boat's heading").
[[nodiscard]] inline double true_from_magnetic(double magnetic_deg, double declination_deg) {
  return wrap_360(magnetic_deg + declination_deg);
}

}  // namespace cavemap::protocol::videoray
