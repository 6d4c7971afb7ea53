#pragma once
// A sonar ray placed in the local frame: what the pose estimator hands the map worker.
//
// The pose estimator turns a SonarPing and the ROV state at the ping's time into this; the beam
// model turns this into cell updates. Neither side needs to know about the other.

#include <cstdint>
#include <limits>
#include <optional>
#include <vector>

#include "cavemap/mapping/echo_detector.hpp"
#include "cavemap/mapping/vec3.hpp"

namespace cavemap::mapping {

struct PlacedRay {
  std::int64_t time_ns = 0;  // UTC receive time of the ping
  Vec3 origin;               // the transducer, local frame (m)
  Vec3 direction;            // unit vector along the beam axis
  Vec3 plane_normal;         // unit normal of the scan plane (the beam's in-plane width lies
                             // across `direction` within the plane; out-of-plane along this)
  double bin_length_m = 0.0;
  std::vector<std::uint8_t> intensities;  // 0..255, bin i starts at i * bin_length_m
  double sigma_m = 0.0;                   // position uncertainty of the origin (1 sigma)
  // The water surface's height in the local frame (z = 0 for the pose estimator's frame, which
  // puts the sea surface at z = 0); NaN when unknown. Nothing above it is water.
  double water_surface_z = std::numeric_limits<double>::quiet_NaN();
  // What the echo detector read in the ping, when it was read where the ray was placed (the
  // daemon's ray road, `cavemap map` on raw records): it travels with the ray into the log, so
  // a map rebuilt from logged rays reads every ping as the live map did, whatever the
  // detector had learnt then (docs/map.md).
  std::optional<PingReading> reading;
};

// Whether the ray's origin, direction and plane normal are all finite: what every sensor model
// checks before it places anything.
[[nodiscard]] inline bool has_finite_geometry(const PlacedRay& ray) {
  return is_finite(ray.origin) && is_finite(ray.direction) && is_finite(ray.plane_normal);
}

}  // namespace cavemap::mapping
