// The georeferenced exports (docs/georeferencing.md): what transforming every point exactly
// into UTM costs, against the same export in local metres measured in the same run, and the
// plan view's resampling onto the UTM grid against merely gathering its columns.
#include <sstream>

#include "bench.hpp"
#include "cavemap/mapping/geo/plan_view.hpp"
#include "cavemap/mapping/geo/projected_frame.hpp"
#include "cavemap/mapping/geo/projected_raster.hpp"
#include "cavemap/mapping/map_export.hpp"

namespace {

using namespace cavemap;

// A walled basin, 0.1 m cells: two long walls and a floor, like a surveyed tunnel.
mapping::OctreeMap basin(int length_cells) {
  mapping::OctreeMap m(mapping::MapParams{0.1, {}, mapping::GeoAnchor{36.0455, 14.1945, 38.4}});
  for (int y = 0; y < length_cells; ++y) {
    for (int z = -100; z < 0; ++z) {
      m.set({0, y, z}, 230);
      m.set({199, y, z}, 230);
    }
    for (int x = 1; x < 199; ++x) m.set({x, y, -100}, 230);
  }
  return m;
}

}  // namespace

CAVEMAP_BENCH(georef_export) {
  mapping::OctreeMap map = basin(ctx.pick(20, 500, 2000));
  const mapping::MapSnapshot snap = map.snapshot();
  auto frame = mapping::geo::ProjectedFrame::create(*snap.params().anchor);
  if (!frame) {
    ctx.note("georef_export: " + frame.error());
    return;
  }
  std::uint64_t cells = 0;
  std::ostringstream local_out, utm_out;
  const double base = bench::seconds([&] {
    cells = mapping::write_ply(snap, local_out, {0.5, nullptr})->cells;
  });
  const double utm = bench::seconds([&] {
    (void)mapping::write_ply(snap, utm_out, {0.5, &*frame});
  });
  const double mpts = static_cast<double>(cells) / 1e6;
  ctx.row("PLY in UTM", mpts / utm, "M points/s",
          "every cell centre through LocalCartesian + UTMUPS");
  ctx.row("baseline: PLY in local metres", mpts / base, "M points/s");
  ctx.row("ratio to baseline", utm / base, "x slower");
  ctx.metric("georef_ply_mpoints_per_s", mpts / utm);

  std::optional<mapping::geo::PlanColumns> cols;
  const double gather = bench::seconds([&] {
    auto c = mapping::geo::plan_columns(snap, 0.5, std::uint64_t{1} << 26);
    if (c) cols.emplace(std::move(*c));
  });
  if (!cols) {
    ctx.note("georef_export: no plan view");
    return;
  }
  std::uint64_t pixels = 0;
  const double resample = bench::seconds([&] {
    auto grid = mapping::geo::grid_over(*frame, cols->grid, 0.0, 0.1, std::uint64_t{1} << 26);
    if (!grid) return;
    pixels = static_cast<std::uint64_t>(grid->width) * static_cast<std::uint64_t>(grid->height);
    std::uint64_t hits = 0;
    mapping::geo::resample(*frame, *grid, cols->grid, 0.0,
                           [&](std::size_t, std::size_t) { ++hits; });
    if (hits == 0) pixels = 0;
  });
  ctx.row("plan view: resampling to UTM", static_cast<double>(pixels) / resample / 1e6,
          "M pixels/s", "an exact inverse projection per pixel");
  ctx.row("baseline: gathering the columns", gather, "s",
          std::to_string(cols->grid.width) + " x " + std::to_string(cols->grid.height));
  ctx.row("resampling / gathering", resample / gather, "x");
  ctx.metric("georef_resample_mpixels_per_s", static_cast<double>(pixels) / resample / 1e6);
}
