// Cell updates per second for one map: the hybrid octree (three brick sizes), the dense array
// and OctoMap, all fed the same cell-update list (cavemap's slice model over a synthetic cave
// survey); bytes per touched cell; whether the structures agree; and the full pipeline from rays
// (cavemap's beam model and DDA against OctoMap's computeRayKeys on the same chords).
#include <algorithm>
#include <cmath>
#include <limits>
#include <optional>
#include <type_traits>

#include <fmt/format.h>

#include "cavemap/mapping/dense_array_map.hpp"
#include "cavemap/mapping/octree_map.hpp"
#include "map_bench_support.hpp"

namespace cavemap::bench {
namespace {

using mapping::BasicOctreeMap;
using mapping::CellKey;
using mapping::DenseArrayMap;
using mapping::MapParams;

constexpr double kInf = std::numeric_limits<double>::infinity();

template <class Map>
double time_lists(Map& map, const MapWorkload& w) {
  return cpu_seconds([&] {
    for (const auto& list : w.per_sweep) apply_updates(map, list);
  });
}

DenseArrayMap make_array(const MapWorkload& w) {
  MapParams p;
  p.resolution_m = kBenchResolution;
  return DenseArrayMap(p, w.lo, {w.hi.x - w.lo.x + 1, w.hi.y - w.lo.y + 1, w.hi.z - w.lo.z + 1});
}

}  // namespace

CAVEMAP_BENCH(map_update) {
  const MapWorkload& w = map_workload(ctx);
  ctx.note(w.description);
  const int reps = ctx.pick(1, 3, 3);
  const auto n = static_cast<double>(w.updates);
  ctx.row(
      "beam model: rays to cell-update list", n / w.beam_seconds / 1e6, "M upd/s",
      fmt::format("{:.0f} rays/s, {:.0f} updates/ping",
                  static_cast<double>(w.rays) / w.beam_seconds, n / static_cast<double>(w.rays)));

  // The octree, at three brick sizes; the default's figures are the headline.
  std::uint64_t touched = 0;
  double octree_rate = 0;
  double octree_bytes = 0;
  const auto octree = [&]<int L>(std::integral_constant<int, L>) {
    double best = kInf;
    mapping::MapStats st;
    for (int r = 0; r < reps; ++r) {
      MapParams p;
      p.resolution_m = kBenchResolution;
      BasicOctreeMap<L> m(p);
      best = std::min(best, time_lists(m, w));
      st = m.stats(true);
    }
    const double rate = n / best;
    const int side = 1 << L;
    const bool is_default = L == mapping::kDefaultBrickLog2;
    ctx.row(fmt::format("octree {}^3 bricks{}", side, is_default ? " (default)" : ""), rate / 1e6,
            "M upd/s",
            fmt::format("{} bricks, {} B/touched cell", st.bricks,
                        static_cast<double>(st.bytes) / static_cast<double>(st.known_cells)));
    if (is_default) {
      octree_rate = rate;
      touched = st.known_cells;
      octree_bytes = static_cast<double>(st.bytes);
    }
    ctx.metric(fmt::format("map_octree{}_updates_per_s", side), rate);
  };
  octree(std::integral_constant<int, 2>{});
  octree(std::integral_constant<int, 3>{});
  octree(std::integral_constant<int, 4>{});
  octree(std::integral_constant<int, 5>{});
  const double t = static_cast<double>(touched);
  ctx.row("touched cells", t, "cells", "cells the survey changed");
  ctx.row("octree bytes per touched cell", octree_bytes / t, "B", "default bricks, all nodes");

  // The dense array over the survey's bounding box: from scratch (filling the box with unknown
  // is part of making the map, as allocating bricks is the octree's), and again with the box
  // already built and resident, the array at its best.
  double array_fresh = kInf, array_warm = kInf;
  std::uint64_t array_bytes = 0;
  std::uint64_t mismatches = 0;
  for (int r = 0; r < reps; ++r) {
    std::optional<DenseArrayMap> made;
    const double build = cpu_seconds([&] { made.emplace(make_array(w)); });
    DenseArrayMap& a = *made;
    array_fresh = std::min(array_fresh, build + time_lists(a, w));
    array_bytes = a.stats().bytes;
    DenseArrayMap warm = make_array(w);
    time_lists(warm, w);  // every page the survey touches is resident now
    array_warm = std::min(array_warm, time_lists(warm, w));
    if (r == reps - 1) {
      // The octree and the array must agree on every cell.
      MapParams p;
      p.resolution_m = kBenchResolution;
      mapping::OctreeMap o(p);
      time_lists(o, w);
      a.for_each_known_cell([&](CellKey k, std::uint8_t v) { mismatches += o.get(k) != v; });
    }
  }
  const double array_rate = n / array_fresh;
  const double array_warm_rate = n / array_warm;
  ctx.row(
      "dense array, from scratch", array_rate / 1e6, "M upd/s",
      fmt::format("{} box, {:.1f} B/touched cell", format_bytes(static_cast<double>(array_bytes)),
                  static_cast<double>(array_bytes) / t));
  ctx.row("dense array, pre-built and resident", array_warm_rate / 1e6, "M upd/s",
          "its best case: updates only");
  ctx.row("octree vs array: cells that differ", static_cast<double>(mismatches), "cells",
          "must be 0");

  // OctoMap, fed the same list with updateNode (lazy), then updateInnerOccupancy().
  double om_update = kInf, om_inner = kInf;
  std::uint64_t om_bytes = 0, om_leaves = 0, om_mismatch = 0;
  for (int r = 0; r < std::min(reps, ctx.pick(1, 1, 2)); ++r) {
    octomap::OcTree tree(kBenchResolution);
    configure_octomap(tree);
    om_update = std::min(om_update, time_lists(tree, w));
    om_inner = std::min(om_inner, cpu_seconds([&] { tree.updateInnerOccupancy(); }));
    om_bytes = tree.memoryUsage();
    om_leaves = tree.getNumLeafNodes();
    if (r == 0) {
      // Parity: OctoMap's log-odds against cavemap's cells (deltas of 1/32 nat are exact in
      // float, so they must agree to rounding).
      MapParams p;
      p.resolution_m = kBenchResolution;
      mapping::OctreeMap o(p);
      time_lists(o, w);
      const double step = o.scale().step;
      for (auto it = tree.begin_leafs(); it != tree.end_leafs(); ++it) {
        const octomap::OcTreeKey k = it.getKey();
        const CellKey c{static_cast<int>(k[0]) - 32768, static_cast<int>(k[1]) - 32768,
                        static_cast<int>(k[2]) - 32768};
        const double ours = (static_cast<int>(o.get(c)) - 128) * step;
        const double theirs = static_cast<double>(it->getLogOdds());
        if (it.getDepth() != 16 || std::abs(ours - theirs) > 1e-3) ++om_mismatch;
      }
    }
  }
  const double om_rate = n / (om_update + om_inner);
  ctx.row("OctoMap updateNode (lazy)", n / om_update / 1e6, "M upd/s", "");
  ctx.row("OctoMap incl. updateInnerOccupancy", om_rate / 1e6, "M upd/s",
          fmt::format("{} leaves, {:.1f} B/touched cell", om_leaves,
                      static_cast<double>(om_bytes) / t));
  ctx.row("octree vs OctoMap: cells that differ", static_cast<double>(om_mismatch), "cells",
          "must be 0");

  ctx.row("octree / array (update rate, both from scratch)", octree_rate / array_rate, "x",
          "goal >= 1");
  ctx.row("octree / array (array pre-built, resident)", octree_rate / array_warm_rate, "x", "");
  ctx.row("octree / OctoMap (update rate)", octree_rate / om_rate, "x", "goal >= 10");
  ctx.row("OctoMap / octree (bytes per touched cell)", static_cast<double>(om_bytes) / octree_bytes,
          "x", "");
  ctx.metric("octree_vs_array_update_ratio", octree_rate / array_rate);
  ctx.metric("octree_vs_prebuilt_array_update_ratio", octree_rate / array_warm_rate);
  ctx.metric("octree_vs_octomap_update_ratio", octree_rate / om_rate);
  ctx.metric("map_octree_updates_per_s", octree_rate);
  ctx.metric("map_array_updates_per_s", array_rate);
  ctx.metric("map_octomap_updates_per_s", om_rate);
  ctx.metric("map_octree_bytes_per_touched_cell", octree_bytes / t);
  ctx.metric("map_octomap_bytes_per_touched_cell", static_cast<double>(om_bytes) / t);
  ctx.metric("map_array_bytes_per_touched_cell", static_cast<double>(array_bytes) / t);
  ctx.metric("map_octree_array_mismatches", static_cast<double>(mismatches));
  ctx.metric("map_octree_octomap_mismatches", static_cast<double>(om_mismatch));

  // The whole pipeline from rays: cavemap's beam model, DDA and map, against OctoMap's own
  // traversal (computeRayKeys + updateNode) of exactly the same chords.
  const mapping::BeamModel& model = bench_beam_model();
  double pipe_best = kInf;
  std::uint64_t pipe_updates = 0;
  for (int r = 0; r < reps; ++r) {
    MapParams p;
    p.resolution_m = kBenchResolution;
    mapping::OctreeMap m(p);
    pipe_updates = 0;
    pipe_best = std::min(pipe_best, cpu_seconds([&] {
                           for (const auto& s : w.survey) {
                             for (const auto& ray : s.rays)
                               pipe_updates += model.integrate_into(ray, m);
                           }
                         }));
  }
  // The same pipeline into a pre-built, resident array: what the structure costs per ray.
  double array_pipe = kInf;
  {
    DenseArrayMap a = make_array(w);
    time_lists(a, w);  // fault every page in first
    for (int r = 0; r < reps; ++r) {
      array_pipe = std::min(array_pipe, cpu_seconds([&] {
                              for (const auto& s : w.survey) {
                                for (const auto& ray : s.rays) model.integrate_into(ray, a);
                              }
                            }));
    }
  }
  const double rays = static_cast<double>(w.rays);
  ctx.row("pipeline: rays into the array (pre-built, resident)", rays / array_pipe, "rays/s", "");
  ctx.row("pipeline: octree / pre-built array", array_pipe / pipe_best, "x", "rays per second");
  ctx.metric("map_pipeline_octree_vs_prebuilt_array_ratio", array_pipe / pipe_best);
  ctx.row("pipeline: rays into the octree", rays / pipe_best, "rays/s",
          fmt::format("{:.1f} M upd/s, {:.0f}x the sonar's ~12 pings/s",
                      static_cast<double>(pipe_updates) / pipe_best / 1e6, rays / pipe_best / 12));
  double om_pipe = 0;
  std::uint64_t om_pipe_updates = 0;
  {
    octomap::OcTree tree(kBenchResolution);
    configure_octomap(tree);
    const auto step = static_cast<float>(mapping::LogOddsScale{}.step);
    octomap::KeyRay keys;
    om_pipe = cpu_seconds([&] {
      for (const auto& s : w.survey) {
        for (const auto& ray : s.rays) {
          model.for_each_chord(ray, [&](mapping::Vec3 a, mapping::Vec3 b, int d) {
            const octomap::point3d pa(static_cast<float>(a.x), static_cast<float>(a.y),
                                      static_cast<float>(a.z));
            const octomap::point3d pb(static_cast<float>(b.x), static_cast<float>(b.y),
                                      static_cast<float>(b.z));
            const float l = static_cast<float>(d) * step;
            if (tree.computeRayKeys(pa, pb, keys)) {  // excludes b's own cell...
              for (const auto& k : keys) tree.updateNode(k, l, true);
              om_pipe_updates += keys.size();
            }
            tree.updateNode(pb, l, true);  // ...so add it, as cavemap's DDA does
            ++om_pipe_updates;
          });
        }
      }
      tree.updateInnerOccupancy();
    });
  }
  ctx.row("pipeline: the same chords into OctoMap", rays / om_pipe, "rays/s",
          fmt::format("{:.2f} M upd/s", static_cast<double>(om_pipe_updates) / om_pipe / 1e6));
  ctx.row("pipeline: octree / OctoMap", om_pipe / pipe_best, "x", "rays per second");
  ctx.metric("map_pipeline_rays_per_s", rays / pipe_best);
  ctx.metric("map_pipeline_octree_vs_octomap_ratio", om_pipe / pipe_best);
}

}  // namespace cavemap::bench
