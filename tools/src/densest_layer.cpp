#include "densest_layer.hpp"

#include <map>

#include "cavemap/mapping/cell_key.hpp"

namespace cavemap::tools {

double densest_layer(const mapping::OctreeMap& map, char axis, std::uint8_t occupied_above) {
  using Geometry = mapping::BrickGeometry<mapping::OctreeMap::kBrickLog2>;
  std::map<int, std::uint64_t> counts;
  map.for_each_brick([&](const mapping::BrickView<mapping::OctreeMap::kBrickLog2>& brick) {
    for (int i = 0; i < Geometry::kCells; ++i) {
      if (brick.cells[i] <= occupied_above) continue;
      const mapping::CellKey k = Geometry::cell_at(brick.key, i);
      ++counts[axis == 'x' ? k.x : axis == 'y' ? k.y : k.z];
    }
  });
  int best = 0;
  std::uint64_t most = 0;
  for (const auto& [c, n] : counts) {
    if (n > most) {
      most = n;
      best = c;
    }
  }
  return (best + 0.5) * map.resolution();
}

}  // namespace cavemap::tools
