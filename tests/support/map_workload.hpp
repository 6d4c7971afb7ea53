#pragma once
// A synthetic sonar survey of a synthetic cave, for the map's benchmarks and tests: a winding
// tunnel of elliptic, rough cross-section; the ROV parked at stations along it (as in the
// thesis's field work, §3.2), sweeping a full circle at each, vertically (cross-sections) and/or
// horizontally. Echoes are ray-cast against the tunnel wall with the noise the thesis describes:
// heavy near the head (§4.1), a strong return at the wall, an acoustic shadow behind it with the
// occasional multipath ghost (Figure 19). Deterministic for a seed.

#include <cstdint>
#include <vector>

#include "cavemap/mapping/placed_ray.hpp"
#include "cavemap/mapping/ray_source.hpp"
#include "cavemap/protocol/records/sonar.hpp"

namespace cavemap::test {

struct SurveyOptions {
  int stations = 10;
  double station_spacing_m = 2.0;
  bool vertical = true;       // a cross-section sweep at each station
  bool horizontal = true;     // and a horizontal one
  int pings_per_sweep = 200;  // step 32 (1.8°), a full circle
  int bins = 300;
  double bin_length_m = 0.0667;  // 300 bins to 20 m
  unsigned seed = 1;
};

// One full circle of the head at one station.
struct Sweep {
  mapping::FixedPose pose;
  protocol::SonarOrientation orientation = protocol::SonarOrientation::vertical_athwartships;
  std::vector<protocol::SonarPing> pings;
  std::vector<mapping::PlacedRay> rays;  // the pings placed with `pose`
};

[[nodiscard]] std::vector<Sweep> make_survey(const SurveyOptions& options);

// The distance from p along the unit vector d to the tunnel wall (max_range if none is met).
[[nodiscard]] double distance_to_wall(mapping::Vec3 p, mapping::Vec3 d, double max_range);
// Whether p lies inside the tunnel (in water).
[[nodiscard]] bool in_water(mapping::Vec3 p);

}  // namespace cavemap::test
