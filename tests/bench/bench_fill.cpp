// Wall filling (docs/fill.md): wall coverage and false-fill rate against ground truth,
// before and after filling, on synthetic tunnels (tests/support/fill_worlds.hpp), for both
// interpolations and for V* given, estimated from the cells and estimated from the track; and
// the time to fill a 100 m × 40 m × 20 m map at 0.1 m against the thesis's algorithm as written
// (every cell of every layer visited through the map, Figure 11's lookups with a set of used
// cells, every pair of clusters compared), run on the same map in the same run.
#include <algorithm>
#include <set>
#include <vector>

#include <fmt/format.h>

#include "bench.hpp"
#include "cavemap/mapping/fill_layer.hpp"
#include "cavemap/mapping/wall_fill.hpp"
#include "fill_worlds.hpp"
#include "map_bench_support.hpp"

namespace cavemap::bench {
namespace {

using namespace mapping;

// The thesis's per-layer algorithm (§2.5), unoptimised as described: "for each cell in the map"
// over the map's bounding box, each read a descent from the root; Build_Cluster's neighbourhood
// read from the map, used cells in an ordered set (iteratively: the recursion would overflow);
// each cluster compared with every other. The quadrilateral step is this project's (the
// thesis's, Figure 13, is not runnable as printed: its extremes are never updated).
std::uint64_t thesis_fill(const MapSnapshot& m, const FillParams& p) {
  const double res = m.resolution();
  const std::uint8_t wall = m.scale().value_for(p.threshold);
  CellKey lo{INT32_MAX, INT32_MAX, INT32_MAX}, hi{INT32_MIN, INT32_MIN, INT32_MIN};
  m.for_each_brick([&](const BrickView<kDefaultBrickLog2>& b) {
    const CellKey o = b.origin();
    const int s = MapSnapshot::Geometry::kSide;
    lo = {std::min(lo.x, o.x), std::min(lo.y, o.y), std::min(lo.z, o.z)};
    hi = {std::max(hi.x, o.x + s - 1), std::max(hi.y, o.y + s - 1), std::max(hi.z, o.z + s - 1)};
  });
  const double r = p.cluster_radius_m / res;
  const int reach = static_cast<int>(r + 1e-9);
  const fill::DirectionField2D direction =
      [v = fill::Vec2{p.direction.x, p.direction.y}](fill::Vec2) { return v; };
  OctreeMap out(m.params());
  std::uint64_t filled = 0;
  for (int z = lo.z; z <= hi.z; ++z) {
    std::set<std::pair<int, int>> used;
    std::vector<fill::Cluster> clusters;
    for (int y = lo.y; y <= hi.y; ++y) {
      for (int x = lo.x; x <= hi.x; ++x) {
        if (used.count({x, y}) || m.get({x, y, z}) < wall) continue;
        fill::Cluster c;
        std::vector<std::pair<int, int>> todo = {{x, y}};
        used.insert({x, y});
        while (!todo.empty()) {
          const auto [cx, cy] = todo.back();
          todo.pop_back();
          const std::uint8_t v = m.get({cx, cy, z});
          c.cells.push_back({cx, cy, v});
          for (int dy = -reach; dy <= reach; ++dy) {
            for (int dx = -reach; dx <= reach; ++dx) {
              if (dx * dx + dy * dy > r * r + 1e-9) continue;
              const std::pair<int, int> n{cx + dx, cy + dy};
              if (used.count(n) || m.get({n.first, n.second, z}) < wall) continue;
              used.insert(n);
              todo.push_back(n);
            }
          }
        }
        double su = 0, sv = 0, sp = 0;
        for (const auto& cell : c.cells) {
          su += cell.u, sv += cell.v, sp += m.scale().probability(cell.value);
        }
        const auto n = static_cast<double>(c.cells.size());
        c.centroid = {su / n, sv / n};
        c.mean_probability = sp / n;
        clusters.push_back(std::move(c));
      }
    }
    fill::PairingStats ps;
    for (const fill::Pair& pair : fill::pair_clusters(clusters, direction, p.cutoff_angle_deg,
                                                      p.max_gap_m / res, true, ps)) {
      const auto& a = clusters[pair.first];
      const auto& b = clusters[pair.second];
      fill::for_each_cell_in_polygon(fill::pair_corners(a, b), [&](int u, int v) {
        if (m.get({u, v, z}) != kUnknownCell) return;
        const std::uint8_t value = fill::interpolate(
            a, b, {static_cast<double>(u), static_cast<double>(v)}, res, p, m.scale());
        if (out.get({u, v, z}) == kUnknownCell) ++filled;
        out.set({u, v, z}, std::max(out.get({u, v, z}), value));
      });
    }
  }
  return filled;
}

std::string pct(double f) {
  return fmt::format("{:.1f} %", f * 100);
}

}  // namespace

CAVEMAP_BENCH(fill_quality) {
  // Worlds a survey team meets: a straight corridor, a narrow tall canyon, a 90° bend; each
  // surveyed every 2 m by vertical scans, clean and with the sonar missing a fifth of the wall
  // cells and seeing a false echo in one free cell in 200.
  const double len = ctx.pick(12.0, 40.0, 60.0);
  const std::vector<test::TunnelWorld> worlds = {
      test::corridor(len, 4, 3), test::canyon(len, 1.2, 8),
      test::bend(len / 2, ctx.pick(10.0, 20.0, 25.0), 4, 3)};
  struct Variant {
    const char* name;
    FillInterpolation interpolation;
    DirectionSource source;
    double cutoff_angle_deg = FillParams{}.cutoff_angle_deg;
  };
  const Variant variants[] = {
      {"linear, V* given", FillInterpolation::linear, DirectionSource::given},
      {"linear, V* from cells", FillInterpolation::linear, DirectionSource::cells},
      {"linear, V* from track", FillInterpolation::linear, DirectionSource::track},
      {"confidence, V* given", FillInterpolation::confidence, DirectionSource::given},
      {"confidence, V* from cells", FillInterpolation::confidence, DirectionSource::cells},
      {"linear, V* from cells, cut-off 10°", FillInterpolation::linear, DirectionSource::cells,
       10.0},
  };
  for (const bool noisy : {false, true}) {
    for (const test::TunnelWorld& w : worlds) {
      test::SurveyParams sp;
      if (noisy) sp.dropout = 0.2, sp.speckle = 0.005;
      const test::SyntheticSurvey s = test::survey(w, sp);
      OctreeMap measured = s.measured;
      const MapSnapshot snap = measured.snapshot();
      for (const Variant& v : variants) {
        FillParams p;
        p.interpolation = v.interpolation;
        p.direction_source = v.source;
        p.cutoff_angle_deg = v.cutoff_angle_deg;
        p.direction = {0, 1, 0};  // the bend's first leg: "given" is one direction for all of it
        FillOptions o;
        o.track = s.track;
        FillResult r = fill_walls(snap, p, o);
        const test::FillScore sc = test::score(s, r.fill.snapshot(), p.threshold);
        const std::string name = fmt::format("{}{}: {}", w.name, noisy ? " (noisy)" : "", v.name);
        ctx.row(
            name, sc.coverage_after * 100, "% covered",
            fmt::format("before {}; false fill {}; filled at any value {}", pct(sc.coverage_before),
                        pct(sc.false_fill_rate), pct(sc.coverage_any)));
        if (!noisy && v.source == DirectionSource::cells &&
            v.interpolation == FillInterpolation::linear) {
          ctx.metric("fill_" + w.name + "_coverage_after", sc.coverage_after);
          ctx.metric("fill_" + w.name + "_false_fill_rate", sc.false_fill_rate);
        }
      }
    }
  }
}

CAVEMAP_BENCH(fill_time) {
  // The map: 100 m × 40 m × 20 m at 0.1 m (1000 × 400 × 200 cells), vertical scans every
  // 2 m. tiny: 20 m × 8 m × 4 m.
  const bool tiny = ctx.size() == Size::tiny;
  const test::TunnelWorld w = tiny ? test::corridor(20, 8, 4) : test::corridor(100, 40, 20);
  const test::SyntheticSurvey s = test::survey(w, {});
  OctreeMap measured = s.measured;
  const MapSnapshot snap = measured.snapshot();
  const MapStats st = snap.stats(true);
  const std::string size =
      fmt::format("{:.0f} × {:.0f} × {:.0f} m, {} known cells, {}", w.width_m, w.centre.back().y,
                  w.height_m, st.known_cells, format_bytes(static_cast<double>(st.bytes)));
  FillParams p;
  p.direction_source = DirectionSource::given;
  FillResult r{OctreeMap(), {}};
  const double fast = cpu_seconds([&] { r = fill_walls(snap, p); });
  ctx.row("fill, V* given (" + size + ")", fast, "s",
          fmt::format("{} cells filled, {} layers, {} clusters, {} pairs", r.stats.cells_filled,
                      r.stats.layers, r.stats.clusters, r.stats.pairs));
  p.direction_source = DirectionSource::cells;
  p.segment_length_m = 100;  // wider than the tunnel (40 m), as docs/fill.md asks
  FillResult e{OctreeMap(), {}};
  const double estimated = cpu_seconds([&] { e = fill_walls(snap, p); });
  ctx.row("fill, V* from cells", estimated, "s",
          fmt::format("{} cells filled", e.stats.cells_filled));
  p.direction_source = DirectionSource::given;
  FillOptions brute;
  brute.brute_force_pairing = true;
  const double brute_s = cpu_seconds([&] { (void)fill_walls(snap, p, brute); });
  ctx.row("fill, brute-force pairing", brute_s, "s",
          fmt::format("{:.2f}× the grid's time", brute_s / fast));
  std::uint64_t thesis_cells = 0;
  const double thesis = cpu_seconds([&] { thesis_cells = thesis_fill(snap, p); });
  ctx.row("baseline: the thesis's algorithm as written", thesis, "s",
          fmt::format("{} cells filled ({})", thesis_cells,
                      thesis_cells == r.stats.cells_filled ? "the same" : "DIFFERENT"));
  ctx.row("speed-up over the thesis's algorithm", thesis / fast, "×", "same map, same run");
  ctx.metric("fill_seconds", fast);
  ctx.metric("fill_speedup_vs_thesis", thesis / fast);
}

}  // namespace cavemap::bench
