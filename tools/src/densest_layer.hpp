#pragma once
// Where `cavemap demo` puts its slices: the cell layer that holds most of the walls.

#include <cstdint>

#include "cavemap/mapping/octree_map.hpp"

namespace cavemap::tools {

// The layer along `axis` ('x', 'y' or 'z') holding the most cells above `occupied_above`, as
// the position of its centre in metres.
[[nodiscard]] double densest_layer(const mapping::OctreeMap& map, char axis,
                                   std::uint8_t occupied_above);

}  // namespace cavemap::tools
