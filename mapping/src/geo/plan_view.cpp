#include "cavemap/mapping/geo/plan_view.hpp"

#include <cmath>
#include <limits>

#include <fmt/format.h>

#include "cavemap/mapping/map_slice.hpp"

namespace cavemap::mapping::geo {

tl::expected<PlanColumns, std::string> plan_columns(const MapSnapshot& map, double threshold,
                                                    std::uint64_t max_columns) {
  using G = MapSnapshot::Geometry;
  const auto box = known_cell_box(map);
  if (!box) return tl::unexpected(std::string("the map has no known cells"));
  const double res = map.resolution();
  const std::int64_t w = std::int64_t{box->hi.x} - box->lo.x + 1;
  const std::int64_t h = std::int64_t{box->hi.y} - box->lo.y + 1;
  if (static_cast<std::uint64_t>(w) * static_cast<std::uint64_t>(h) > max_columns) {
    return tl::unexpected(
        fmt::format("the map spans {} x {} columns, more than the limit of {}", w, h, max_columns));
  }
  PlanColumns p;
  p.grid.x0 = box->lo.x * res;
  p.grid.y0 = box->lo.y * res;
  p.grid.pixel_m = res;
  p.grid.width = static_cast<int>(w);
  p.grid.height = static_cast<int>(h);
  const auto n = static_cast<std::size_t>(w * h);
  p.deepest_z.assign(n, std::numeric_limits<float>::quiet_NaN());
  p.shallowest_z.assign(n, std::numeric_limits<float>::quiet_NaN());
  p.occupied.assign(n, 0);
  p.known.assign(n, 0);
  map.for_each_brick([&](const BrickView<MapSnapshot::kBrickLog2>& b) {
    for (int i = 0; i < G::kCells; ++i) {
      const std::uint8_t v = b.cells[i];
      if (v == kUnknownCell) continue;
      const CellKey k = G::cell_at(b.key, i);
      const auto at =
          static_cast<std::size_t>(std::int64_t{k.y - box->lo.y} * w + (k.x - box->lo.x));
      p.known[at] = 1;
      if (!(map.scale().probability(v) > threshold)) continue;
      const auto z = static_cast<float>((k.z + 0.5) * res);
      ++p.occupied[at];
      if (std::isnan(p.deepest_z[at]) || z < p.deepest_z[at]) p.deepest_z[at] = z;
      if (std::isnan(p.shallowest_z[at]) || z > p.shallowest_z[at]) p.shallowest_z[at] = z;
    }
  });
  return p;
}

}  // namespace cavemap::mapping::geo
