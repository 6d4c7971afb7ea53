// Cell updates per second for one map: the hybrid octree (four brick sizes), the dense array
// and OctoMap, all fed the same cell-update list, for two workloads over one synthetic cave
// survey: the slice model's list (it reads nothing of the map) and the default fan model's, as it
// applies it to the map it reads as its prior. Bytes per touched cell; whether the structures
// agree; and the whole pipeline from rays (the model, its walk and the map) into the octree and
// into a pre-built array, and, for the slice model, against OctoMap's computeRayKeys on the same
// chords.
#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <optional>
#include <string>
#include <string_view>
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
using mapping::OctreeMap;

constexpr double kInf = std::numeric_limits<double>::infinity();

template <class Map>
double time_lists(Map& map, const MapWorkload& w) {
  return cpu_seconds([&] {
    for (const auto& list : w.per_sweep) apply_updates(map, list);
  });
}

DenseArrayMap make_array(const MapWorkload& w) {
  return DenseArrayMap(bench_params(), w.lo,
                       {w.hi.x - w.lo.x + 1, w.hi.y - w.lo.y + 1, w.hi.z - w.lo.z + 1});
}

// Every cell back to unknown, the pages staying resident.
void clear_cells(DenseArrayMap& a) {
  a.for_each_known_cell([&](CellKey k, std::uint8_t) { a.set(k, mapping::kUnknownCell); });
}

// f(key) for every cell the map holds as other than unknown.
template <class F>
void for_each_known(const OctreeMap& m, F&& f) {
  m.for_each_brick([&](const mapping::BrickView<OctreeMap::kBrickLog2>& b) {
    for (int i = 0; i < OctreeMap::kBrickCells; ++i) {
      if (b.cells[i] != mapping::kUnknownCell) f(OctreeMap::Geometry::cell_at(b.key, i));
    }
  });
}
template <class F>
void for_each_known(const DenseArrayMap& m, F&& f) {
  m.for_each_known_cell([&](CellKey k, std::uint8_t) { f(k); });
}

// The cells that differ between two maps, over the cells either of them knows.
template <class A, class B>
std::uint64_t cells_differ(const A& a, const B& b) {
  std::uint64_t n = 0;
  for_each_known(a, [&](CellKey k) { n += a.get(k) != b.get(k); });
  for_each_known(b, [&](CellKey k) { n += a.get(k) == mapping::kUnknownCell; });
  return n;
}

// One workload's row and metric names: the slice model's metrics keep the names they have always
// had; the fan model's are map_fan_*.
struct Workload {
  const MapWorkload& lists;
  std::string tag;  // empty for the slice model
  [[nodiscard]] std::string row(std::string_view name) const {
    return tag.empty() ? std::string(name) : fmt::format("{}: {}", tag, name);
  }
  [[nodiscard]] std::string key(std::string_view name) const {
    if (tag.empty()) return std::string(name);
    return fmt::format("map_{}_{}", tag, name.starts_with("map_") ? name.substr(4) : name);
  }
};

// Every structure fed the workload's lists: update rates, memory, and that they agree. In rounds
// of every structure in turn, the best of each kept: a change of the machine's load between
// rounds then reaches all of them, not one.
void time_structures(Context& ctx, const Workload& wl, int reps) {
  const MapWorkload& w = wl.lists;
  const auto n = static_cast<double>(w.updates);
  // The reference for the parity checks.
  OctreeMap reference(bench_params());
  time_lists(reference, w);

  // The octree at four brick sizes (2^2 to 2^5 cells a side); the default's figures are the
  // headline. The dense array over the workload's bounding box: from scratch (filling the box
  // with unknown is part of making the map, as allocating bricks is the octree's), and again
  // with the box already built and resident, the array at its best. OctoMap, fed the same list
  // with updateNode (lazy), then updateInnerOccupancy().
  std::array<double, 4> octree_best{kInf, kInf, kInf, kInf};
  std::array<mapping::MapStats, 4> octree_stats{};
  double array_fresh = kInf, array_warm = kInf, om_update = kInf, om_inner = kInf;
  std::uint64_t array_bytes = 0, om_bytes = 0, om_leaves = 0;
  std::uint64_t mismatches = 0, om_mismatch = 0;
  DenseArrayMap warm = make_array(w);
  time_lists(warm, w);  // every page the survey touches is resident now
  for (int r = 0; r < reps; ++r) {
    const auto octree = [&]<int L>(std::integral_constant<int, L>) {
      BasicOctreeMap<L> m(bench_params());
      octree_best[L - 2] = std::min(octree_best[L - 2], time_lists(m, w));
      octree_stats[L - 2] = m.stats(true);
    };
    octree(std::integral_constant<int, 2>{});
    octree(std::integral_constant<int, 3>{});
    octree(std::integral_constant<int, 4>{});
    octree(std::integral_constant<int, 5>{});
    {
      std::optional<DenseArrayMap> made;
      const double build = cpu_seconds([&] { made.emplace(make_array(w)); });
      array_fresh = std::min(array_fresh, build + time_lists(*made, w));
      array_bytes = made->stats().bytes;
      if (r == 0) mismatches = cells_differ(reference, *made);  // must agree on every cell
    }
    array_warm = std::min(array_warm, time_lists(warm, w));
    if (r < ctx.pick(1, 1, 2)) {
      octomap::OcTree tree(kBenchResolution);
      configure_octomap(tree);
      om_update = std::min(om_update, time_lists(tree, w));
      om_inner = std::min(om_inner, cpu_seconds([&] { tree.updateInnerOccupancy(); }));
      om_bytes = tree.memoryUsage();
      om_leaves = tree.getNumLeafNodes();
      if (r == 0) {
        // Parity: OctoMap's log-odds against cavemap's cells (deltas of 1/32 nat are exact in
        // float, so they must agree to rounding).
        const double step = reference.scale().step;
        for (auto it = tree.begin_leafs(); it != tree.end_leafs(); ++it) {
          const octomap::OcTreeKey k = it.getKey();
          const CellKey c{static_cast<int>(k[0]) - 32768, static_cast<int>(k[1]) - 32768,
                          static_cast<int>(k[2]) - 32768};
          const double ours = (static_cast<int>(reference.get(c)) - 128) * step;
          const double theirs = static_cast<double>(it->getLogOdds());
          if (it.getDepth() != 16 || std::abs(ours - theirs) > 1e-3) ++om_mismatch;
        }
      }
    }
  }

  for (int i = 0; i < 4; ++i) {
    const mapping::MapStats& st = octree_stats[static_cast<std::size_t>(i)];
    const int side = 4 << i;
    ctx.row(wl.row(fmt::format("octree {}^3 bricks{}", side,
                               i + 2 == mapping::kDefaultBrickLog2 ? " (default)" : "")),
            n / octree_best[static_cast<std::size_t>(i)] / 1e6, "M upd/s",
            fmt::format("{} bricks, {:.1f} B/touched cell", st.bricks,
                        static_cast<double>(st.bytes) / static_cast<double>(st.known_cells)));
    ctx.metric(wl.key(fmt::format("map_octree{}_updates_per_s", side)),
               n / octree_best[static_cast<std::size_t>(i)]);
  }
  constexpr auto kDefault = static_cast<std::size_t>(mapping::kDefaultBrickLog2 - 2);
  const double octree_rate = n / octree_best[kDefault];
  const double t = static_cast<double>(octree_stats[kDefault].known_cells);
  const auto octree_bytes = static_cast<double>(octree_stats[kDefault].bytes);
  ctx.row(wl.row("touched cells"), t, "cells", "cells the survey changed");
  ctx.row(wl.row("octree bytes per touched cell"), octree_bytes / t, "B",
          "default bricks, all nodes");
  const double array_rate = n / array_fresh;
  const double array_warm_rate = n / array_warm;
  ctx.row(
      wl.row("dense array, from scratch"), array_rate / 1e6, "M upd/s",
      fmt::format("{} box, {:.1f} B/touched cell", format_bytes(static_cast<double>(array_bytes)),
                  static_cast<double>(array_bytes) / t));
  ctx.row(wl.row("dense array, pre-built and resident"), array_warm_rate / 1e6, "M upd/s",
          "its best case: updates only");
  ctx.row(wl.row("octree vs array: cells that differ"), static_cast<double>(mismatches), "cells",
          "must be 0");

  const double om_rate = n / (om_update + om_inner);
  ctx.row(wl.row("OctoMap updateNode (lazy)"), n / om_update / 1e6, "M upd/s", "");
  ctx.row(wl.row("OctoMap incl. updateInnerOccupancy"), om_rate / 1e6, "M upd/s",
          fmt::format("{} leaves, {:.1f} B/touched cell", om_leaves,
                      static_cast<double>(om_bytes) / t));
  ctx.row(wl.row("octree vs OctoMap: cells that differ"), static_cast<double>(om_mismatch), "cells",
          "must be 0");

  ctx.row(wl.row("octree / array (update rate, both from scratch)"), octree_rate / array_rate, "x",
          "goal >= 1");
  ctx.row(wl.row("octree / array (array pre-built, resident)"), octree_rate / array_warm_rate, "x",
          "goal >= 0.8");
  ctx.row(wl.row("octree / OctoMap (update rate)"), octree_rate / om_rate, "x", "goal >= 25");
  ctx.row(wl.row("OctoMap / octree (bytes per touched cell)"),
          static_cast<double>(om_bytes) / octree_bytes, "x", "");
  ctx.metric(wl.key("octree_vs_array_update_ratio"), octree_rate / array_rate);
  ctx.metric(wl.key("octree_vs_prebuilt_array_update_ratio"), octree_rate / array_warm_rate);
  ctx.metric(wl.key("octree_vs_octomap_update_ratio"), octree_rate / om_rate);
  ctx.metric(wl.key("map_octree_updates_per_s"), octree_rate);
  ctx.metric(wl.key("map_array_updates_per_s"), array_rate);
  ctx.metric(wl.key("map_octomap_updates_per_s"), om_rate);
  ctx.metric(wl.key("map_octree_bytes_per_touched_cell"), octree_bytes / t);
  ctx.metric(wl.key("map_octomap_bytes_per_touched_cell"), static_cast<double>(om_bytes) / t);
  ctx.metric(wl.key("map_array_bytes_per_touched_cell"), static_cast<double>(array_bytes) / t);
  ctx.metric(wl.key("map_octree_array_mismatches"), static_cast<double>(mismatches));
  ctx.metric(wl.key("map_octree_octomap_mismatches"), static_cast<double>(om_mismatch));
}

// The whole pipeline from rays: each pass takes a model from make_model() (fresh, for a model
// that learns from the pings) and integrates every ray of the survey into the map.
struct Pipeline {
  double octree_seconds = kInf;
  double array_seconds = kInf;
  std::uint64_t updates = 0;        // as the model counts them
  std::optional<OctreeMap> octree;  // the last pass's maps
  std::optional<DenseArrayMap> array;
};

template <class MakeModel>
Pipeline time_pipeline(Context& ctx, const Workload& wl, int reps, MakeModel&& make_model) {
  const MapWorkload& w = wl.lists;
  Pipeline p;
  const auto pass = [&](auto& map) {
    auto&& model = make_model();
    p.updates = 0;
    return cpu_seconds([&] {
      for (const auto& s : w.survey) {
        for (const auto& ray : s.rays) p.updates += model.integrate_into(ray, map);
      }
    });
  };
  // Into a fresh octree, and into a pre-built, resident array with every cell unknown at the
  // start of each pass (what the structure costs per ray), in turn.
  p.array.emplace(make_array(w));
  time_lists(*p.array, w);  // fault every page in first
  for (int r = 0; r < reps; ++r) {
    p.octree.emplace(bench_params());
    p.octree_seconds = std::min(p.octree_seconds, pass(*p.octree));
    clear_cells(*p.array);
    p.array_seconds = std::min(p.array_seconds, pass(*p.array));
  }
  const double rays = static_cast<double>(w.rays);
  ctx.row(wl.row("pipeline: rays into the array (pre-built, resident)"), rays / p.array_seconds,
          "rays/s", "");
  ctx.row(wl.row("pipeline: rays into the octree"), rays / p.octree_seconds, "rays/s",
          fmt::format("{:.1f} M upd/s, {:.0f}x the sonar's ~12 pings/s",
                      static_cast<double>(p.updates) / p.octree_seconds / 1e6,
                      rays / p.octree_seconds / 12));
  ctx.row(wl.row("pipeline: octree / pre-built array"), p.array_seconds / p.octree_seconds, "x",
          "rays per second");
  ctx.row(wl.row("pipeline: array vs octree: cells that differ"),
          static_cast<double>(cells_differ(*p.octree, *p.array)), "cells", "must be 0");
  ctx.metric(wl.key("map_pipeline_octree_vs_prebuilt_array_ratio"),
             p.array_seconds / p.octree_seconds);
  ctx.metric(wl.key("map_pipeline_rays_per_s"), rays / p.octree_seconds);
  return p;
}

// OctoMap's own traversal (computeRayKeys + updateNode) of exactly the slice model's chords.
void slice_pipeline_into_octomap(Context& ctx, const MapWorkload& w, double octree_seconds) {
  const mapping::BeamModel& model = bench_beam_model();
  octomap::OcTree tree(kBenchResolution);
  configure_octomap(tree);
  const auto step = static_cast<float>(mapping::LogOddsScale{}.step);
  octomap::KeyRay keys;
  std::uint64_t om_pipe_updates = 0;
  const double om_pipe = cpu_seconds([&] {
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
  const double rays = static_cast<double>(w.rays);
  ctx.row("pipeline: the same chords into OctoMap", rays / om_pipe, "rays/s",
          fmt::format("{:.2f} M upd/s", static_cast<double>(om_pipe_updates) / om_pipe / 1e6));
  ctx.row("pipeline: octree / OctoMap", om_pipe / octree_seconds, "x", "rays per second");
  ctx.metric("map_pipeline_octree_vs_octomap_ratio", om_pipe / octree_seconds);
}

}  // namespace

CAVEMAP_BENCH(map_update) {
  const int reps = ctx.pick(1, 3, 3);

  // The slice model: its update list does not depend on the map it feeds.
  const Workload slice{map_workload(ctx), ""};
  ctx.note(slice.lists.description);
  const auto n = static_cast<double>(slice.lists.updates);
  const auto rays = static_cast<double>(slice.lists.rays);
  ctx.row(
      "beam model: rays to cell-update list", n / slice.lists.beam_seconds / 1e6, "M upd/s",
      fmt::format("{:.0f} rays/s, {:.0f} updates/ping", rays / slice.lists.beam_seconds, n / rays));
  time_structures(ctx, slice, reps);
  const Pipeline slice_pipe = time_pipeline(
      ctx, slice, reps, []() -> const mapping::BeamModel& { return bench_beam_model(); });
  slice_pipeline_into_octomap(ctx, slice.lists, slice_pipe.octree_seconds);

  // The fan model, the default: the updates it applies to the map it reads as its prior, which
  // it writes a ping's arc first, then a brick at a time.
  const Workload fan{fan_workload(ctx), "fan"};
  ctx.note(fan.lists.description);
  const auto fan_n = static_cast<double>(fan.lists.updates);
  ctx.row(fan.row("fan model into its octree, updates recorded"),
          fan_n / fan.lists.beam_seconds / 1e6, "M upd/s",
          fmt::format("{:.0f} rays/s, {:.0f} updates/ping", rays / fan.lists.beam_seconds,
                      fan_n / rays));
  time_structures(ctx, fan, reps);
  // Into the octree the model reads its prior a brick at a time (brick_cells) and writes its
  // free cells a brick at a time (brick_for_write), its arc through update(); into the array it
  // reads each 8^3 block through 512 get() calls and writes every cell through update().
  const Pipeline fan_pipe = time_pipeline(ctx, fan, reps, [] { return bench_fan_model(); });
  // The recorded list is what the model did: replayed, it makes the model's own map.
  OctreeMap replayed(bench_params());
  time_lists(replayed, fan.lists);
  const auto replay_differ = static_cast<double>(cells_differ(replayed, *fan_pipe.octree));
  ctx.row(fan.row("replayed list vs the model's octree: cells that differ"), replay_differ, "cells",
          "must be 0");
  ctx.metric(fan.key("map_replay_mismatches"), replay_differ);
}

}  // namespace cavemap::bench
