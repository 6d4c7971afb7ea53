#include "cavemap/sim/world/map_accuracy.hpp"

#include "cavemap/mapping/cell_key.hpp"

namespace cavemap::sim::world {

tl::expected<AccuracyReport, std::string> map_accuracy(const TruthSurface& truth,
                                                       const mapping::OctreeMap& map,
                                                       const std::vector<std::uint8_t>* visibility,
                                                       std::uint8_t occupied_above) {
  auto meter = AccuracyMeter::create(truth, map.resolution());
  if (!meter) return tl::unexpected(meter.error());
  meter->set_visibility(visibility);
  using Geometry = mapping::BrickGeometry<mapping::OctreeMap::kBrickLog2>;
  std::string error;
  map.for_each_brick([&](const mapping::BrickView<mapping::OctreeMap::kBrickLog2>& brick) {
    for (int i = 0; i < Geometry::kCells; ++i) {
      if (brick.cells[i] <= occupied_above || !error.empty()) continue;
      const mapping::CellKey key = Geometry::cell_at(brick.key, i);
      if (auto r = meter->add(mapping::center_of(key, map.resolution())); !r) error = r.error();
    }
  });
  if (!error.empty()) return tl::unexpected(error);
  return meter->report();
}

}  // namespace cavemap::sim::world
