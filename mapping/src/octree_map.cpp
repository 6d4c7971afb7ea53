#include "cavemap/mapping/octree_map.hpp"

#include <random>

namespace cavemap::mapping {

namespace octree_detail {

LiveCounters& live_counters() {
  static LiveCounters counters;
  return counters;
}

}  // namespace octree_detail

std::uint64_t new_map_lineage() {
  // A random start per process, so lineages from before a restart are not reused, and a counter
  // after it, so that two maps in one process never collide.
  static std::atomic<std::uint64_t> next{[] {
    std::random_device rd;
    return (static_cast<std::uint64_t>(rd()) << 32) ^ static_cast<std::uint64_t>(rd());
  }()};
  return next.fetch_add(1, std::memory_order_relaxed);
}

// The sizes the benchmarks compare; the default is one of them.
template class BasicOctreeMap<3>;
template class BasicOctreeMap<4>;
template class BasicOctreeMap<5>;
template class BasicMapSnapshot<3>;
template class BasicMapSnapshot<4>;
template class BasicMapSnapshot<5>;

}  // namespace cavemap::mapping
