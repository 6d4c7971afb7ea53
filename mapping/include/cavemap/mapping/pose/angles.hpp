#pragma once
// Angles for the pose estimator: compass headings (degrees, 0 = north, clockwise) on the circle.
// SeaNet bearings are protocol::seanet's (docs/protocols/seanet.md), placed by head_geometry.hpp.

#include <cmath>
#include <numbers>

#include "cavemap/mapping/vec3.hpp"

namespace cavemap::mapping::pose {

[[nodiscard]] constexpr double deg_to_rad(double deg) {
  return deg * kRadPerDegree;
}
[[nodiscard]] constexpr double rad_to_deg(double rad) {
  return rad * (180.0 / std::numbers::pi);
}

// The same direction in [0, 360).
[[nodiscard]] inline double wrap_360(double deg) {
  double w = std::fmod(deg, 360.0);
  if (w < 0.0) w += 360.0;
  // -1e-17 + 360 rounds to 360.0 exactly: that is north, 0.
  if (w >= 360.0) w -= 360.0;
  return w;
}

// The turn from heading `from` to heading `to` along the shorter arc, in [-180, 180):
// positive clockwise. Exactly opposite headings give -180 (either way is as short).
[[nodiscard]] inline double heading_delta_deg(double from, double to) {
  const double d = wrap_360(to - from);
  return d >= 180.0 ? d - 360.0 : d;
}

// A fraction f of the way from heading a to heading b, never the long way round.
[[nodiscard]] inline double lerp_heading_deg(double a, double b, double f) {
  return wrap_360(a + f * heading_delta_deg(a, b));
}

}  // namespace cavemap::mapping::pose
