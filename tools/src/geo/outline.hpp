#pragma once
// The cave's outline at a depth (docs/georeferencing.md): the footprint of the occupied cells
// of the one cell layer holding that depth, as polygons along the cells' edges (GDAL's
// polygonize, cells touching at a corner joined), in the local frame.

#include <cstdint>
#include <memory>
#include <string>

#include <ogr_geometry.h>
#include <tl/expected.hpp>

#include "cavemap/mapping/octree_map.hpp"

namespace cavemap::tools::geo {

struct Outline {
  std::unique_ptr<OGRMultiPolygon> polygons;  // local frame, metres; z = the layer's centre
  double depth_m = 0.0;                       // as asked
  double layer_z_m = 0.0;                     // the layer's centre
  std::uint64_t cells = 0;                    // occupied cells in the layer
  double area_m2 = 0.0;
};

// Occupied: probability above `threshold`. An error for a depth outside the map.
[[nodiscard]] tl::expected<Outline, std::string> outline_at_depth(const mapping::MapSnapshot& map,
                                                                  double depth_m, double threshold);

}  // namespace cavemap::tools::geo
