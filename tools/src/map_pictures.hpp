#pragma once
// Small exports of a map file for `cavemap demo` while `cavemap export` and `cavemap slice`
// (branch api-map) are not in this build: occupied cells as a PLY point cloud, and axis-aligned
// slices as PNG (libpng). The demo prefers the real exporters when the binary has them.

#include <cstdint>
#include <filesystem>
#include <string>

#include <tl/expected.hpp>

#include "cavemap/mapping/octree_map.hpp"

namespace cavemap::tools {

// Occupied cells (value above occupied_above) as an ASCII PLY of their centres, coloured by
// height. Returns the number of points.
tl::expected<std::uint64_t, std::string> write_occupied_ply(const mapping::OctreeMap& map,
                                                            const std::filesystem::path& path,
                                                            std::uint8_t occupied_above);

// The cell layer across `axis` ('x', 'y' or 'z') that contains `at_m`, over the map's bounds, as
// an 8-bit RGB PNG, `factor` pixels per cell: unknown grey, free towards black, occupied towards
// white-hot (yellow). Rows run north (or up) to the top.
tl::expected<void, std::string> write_slice_png(const mapping::OctreeMap& map, char axis,
                                                double at_m, const std::filesystem::path& path,
                                                int factor = 4);

// The layer along `axis` holding the most occupied cells (a good default slice), in metres.
[[nodiscard]] double densest_layer(const mapping::OctreeMap& map, char axis,
                                   std::uint8_t occupied_above);

}  // namespace cavemap::tools
