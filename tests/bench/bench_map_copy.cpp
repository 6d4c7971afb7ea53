// Copy time against map size: the octree's O(1) copy (and what the first ping after a copy pays
// to un-share what it touches), against the array's and OctoMap's deep copies of the same maps.
#include <algorithm>
#include <vector>

#include <fmt/format.h>

#include "cavemap/mapping/dense_array_map.hpp"
#include "cavemap/mapping/octree_map.hpp"
#include "map_bench_support.hpp"

namespace cavemap::bench {

CAVEMAP_BENCH(map_copy) {
  const MapWorkload& w = map_workload(ctx);
  const std::size_t total = w.per_sweep.size();
  std::vector<std::size_t> sizes =
      ctx.size() == Size::full
          ? std::vector<std::size_t>{1, std::max<std::size_t>(1, total / 4),
                                     std::max<std::size_t>(1, total / 2), total}
          : std::vector<std::size_t>{1, total};
  sizes.erase(std::unique(sizes.begin(), sizes.end()), sizes.end());
  mapping::MapParams params;
  params.resolution_m = kBenchResolution;
  double largest_octree_ns = 0, largest_array_s = 0, largest_octomap_s = 0;

  for (const std::size_t sweeps : sizes) {
    mapping::OctreeMap map(params);
    octomap::OcTree tree(kBenchResolution);
    configure_octomap(tree);
    mapping::CellKey lo = w.per_sweep[0].front().key, hi = lo;
    for (std::size_t s = 0; s < sweeps; ++s) {
      apply_updates(map, w.per_sweep[s]);
      apply_updates(tree, w.per_sweep[s]);
      for (const CellUpdate& u : w.per_sweep[s]) {
        lo = {std::min(lo.x, u.key.x), std::min(lo.y, u.key.y), std::min(lo.z, u.key.z)};
        hi = {std::max(hi.x, u.key.x), std::max(hi.y, u.key.y), std::max(hi.z, u.key.z)};
      }
    }
    tree.updateInnerOccupancy();
    const mapping::MapStats st = map.stats();
    const std::string size =
        fmt::format("{} sweeps, {}", sweeps, format_bytes(static_cast<double>(st.bytes)));

    // The octree: copy and drop, many times.
    const int n = ctx.pick(100, 20000, 1000000);
    const double octree_s = cpu_seconds([&] {
      for (int i = 0; i < n; ++i) {
        mapping::OctreeMap copy(map);
        (void)copy;
      }
    });
    const double octree_ns = octree_s / n * 1e9;
    ctx.row(fmt::format("octree copy ({})", size), octree_ns, "ns", "O(1): one reference");
    // What un-sharing costs: the next sweep's first ping into a fresh copy, against the same
    // ping into a map that shares nothing.
    const auto& next = w.per_sweep[sweeps % total];
    const std::size_t ping = std::min<std::size_t>(next.size(), 600);
    const std::vector<CellUpdate> first_ping(next.begin(), next.begin() + static_cast<long>(ping));
    double shared_s = 1e9, own_s = 1e9;
    for (int r = 0; r < 5; ++r) {
      mapping::OctreeMap copy(map);
      shared_s = std::min(shared_s, cpu_seconds([&] { apply_updates(copy, first_ping); }));
      own_s = std::min(own_s, cpu_seconds([&] { apply_updates(copy, first_ping); }));
    }
    ctx.row(fmt::format("octree: one ping into a fresh copy ({})", size), shared_s * 1e6, "us",
            fmt::format("{:.0f} us into an unshared map; the difference copies the bricks it "
                        "touches",
                        own_s * 1e6));

    // The array over this map's box, and OctoMap: deep copies.
    const mapping::CellKey box{hi.x - lo.x + 1, hi.y - lo.y + 1, hi.z - lo.z + 1};
    mapping::DenseArrayMap array(params, lo, box);
    const int m = ctx.pick(1, 3, 5);
    double array_s = 1e9;
    for (int r = 0; r < m; ++r) {
      array_s = std::min(array_s, cpu_seconds([&] {
                           mapping::DenseArrayMap copy(array);
                           (void)copy;
                         }));
    }
    ctx.row(
        fmt::format("array copy ({} box)", format_bytes(static_cast<double>(array.stats().bytes))),
        array_s * 1e3, "ms", "");
    double octomap_s = 1e9;
    for (int r = 0; r < m; ++r) {
      octomap_s = std::min(octomap_s, cpu_seconds([&] {
                             octomap::OcTree copy(tree);
                             (void)copy;
                           }));
    }
    ctx.row(fmt::format("OctoMap copy ({})", format_bytes(static_cast<double>(tree.memoryUsage()))),
            octomap_s * 1e3, "ms", "");
    largest_octree_ns = octree_ns;
    largest_array_s = array_s;
    largest_octomap_s = octomap_s;
  }
  ctx.metric("map_copy_octree_ns", largest_octree_ns);
  ctx.metric("map_copy_array_ms", largest_array_s * 1e3);
  ctx.metric("map_copy_octomap_ms", largest_octomap_s * 1e3);
  ctx.metric("map_copy_octomap_vs_octree_ratio", largest_octomap_s * 1e9 / largest_octree_ns);
}

}  // namespace cavemap::bench
