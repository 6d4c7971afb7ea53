#pragma once
// The map seen from above (docs/georeferencing.md, "Plan view"): per column of cells, the
// deepest and the shallowest occupied cell and how many are occupied, with "known" telling a
// column the sonar saw (but found empty) from one it never saw.

#include <cstdint>
#include <string>
#include <vector>

#include <tl/expected.hpp>

#include "cavemap/mapping/geo/projected_raster.hpp"
#include "cavemap/mapping/octree_map.hpp"

namespace cavemap::mapping::geo {

struct PlanColumns {
  LocalGrid grid;  // one pixel per map column, over the known cells' extent
  // Per pixel: the z (local, m, cell centre) of the lowest and highest occupied cell; the
  // count of occupied cells; whether any cell of the column is known.
  std::vector<float> deepest_z, shallowest_z;
  std::vector<std::uint32_t> occupied;
  std::vector<std::uint8_t> known;
};

// Occupied: probability above `threshold`. An error for an empty map, or one whose extent
// holds more than `max_columns` columns.
[[nodiscard]] tl::expected<PlanColumns, std::string> plan_columns(const MapSnapshot& map,
                                                                  double threshold,
                                                                  std::uint64_t max_columns);

}  // namespace cavemap::mapping::geo
