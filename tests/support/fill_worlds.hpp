#pragma once
// Synthetic tunnels with known walls, for wall filling's tests and benchmark (docs/fill.md):
// a straight corridor, a narrow tall canyon and a 90° bend, each a rectangular cross-section
// swept along a centreline. A "survey" of one is what vertical athwartships scans at stations
// along it leave in a map (thesis §3.2, the vertical scans): at each station one plane of cells
// across the tunnel, its walls occupied and its inside free; the ground truth is every wall cell
// between the first and the last station. Deterministic for a seed.

#include <cstdint>
#include <string>
#include <vector>

#include "cavemap/mapping/octree_map.hpp"
#include "cavemap/mapping/vec3.hpp"

namespace cavemap::test {

struct TunnelWorld {
  std::string name;
  std::vector<mapping::Vec3> centre;   // the floor's centreline, densely sampled
  std::vector<mapping::Vec3> tangent;  // unit, horizontal
  double width_m = 4.0;
  double height_m = 4.0;
};

// Along +y from the origin.
[[nodiscard]] TunnelWorld corridor(double length_m, double width_m, double height_m);
// The same shape, named: narrow and tall (a gorge, thesis Figure 12's problem).
[[nodiscard]] TunnelWorld canyon(double length_m, double width_m, double height_m);
// North for `leg_m`, a 90° turn to the east of radius `radius_m`, east for `leg_m`.
[[nodiscard]] TunnelWorld bend(double leg_m, double radius_m, double width_m, double height_m);

struct SurveyParams {
  double resolution_m = 0.1;
  double spacing_m = 2.0;  // between stations along the centreline
  double dropout = 0.0;    // fraction of wall cells the sonar missed
  double speckle = 0.0;    // fraction of free cells seen as occupied (false echoes)
  double p_wall = 0.9;
  double p_free = 0.3;
  std::uint32_t seed = 1;
};

struct SyntheticSurvey {
  mapping::OctreeMap measured;
  mapping::OctreeMap truth;          // wall cells between the first and the last station
  std::vector<mapping::Vec3> track;  // the stations, at mid-height
  std::uint64_t truth_cells = 0;
};

[[nodiscard]] SyntheticSurvey survey(const TunnelWorld& world, const SurveyParams& params);

struct FillScore {
  double coverage_before = 0;  // truth cells the measured map has at or above the threshold
  double coverage_after = 0;   // ... measured or filled
  double coverage_any = 0;     // ... measured at or above it, or filled at any value
  double false_fill_rate = 0;  // filled cells with no truth cell within one cell
  std::uint64_t filled = 0, false_filled = 0;
};

[[nodiscard]] FillScore score(const SyntheticSurvey& s, const mapping::MapSnapshot& fill,
                              double threshold);

}  // namespace cavemap::test
