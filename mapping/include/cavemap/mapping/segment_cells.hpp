#pragma once
// The cells a straight segment crosses, from end point to end point: the map's one cell walk
// (cell_walk.hpp) between the segment's two end cells.
//
// Every cell whose interior the segment passes through is visited exactly once, in order from a
// to b, each one a face neighbour of the last. Where the segment passes exactly through an edge
// or a corner, one of the touching cells is taken (the earlier axis, x before y before z); the
// choice depends only on the input, so the traversal is deterministic. The number of steps is
// fixed in advance (the Manhattan distance between the end cells) and no axis ever steps past its
// end cell, so rounding can neither loop nor overshoot.

#include <cstdint>
#include <cstdlib>

#include "cavemap/mapping/cell_key.hpp"
#include "cavemap/mapping/cell_walk.hpp"
#include "cavemap/mapping/vec3.hpp"

namespace cavemap::mapping {

// Calls f(CellKey) for each cell crossed by the segment a–b (metres). Returns the number of cells
// visited; 0 if an end point is not finite or outside the key range.
template <class F>
std::uint32_t for_each_cell_on_segment(Vec3 a, Vec3 b, double resolution, F&& f) {
  const auto ka = cell_of(a, resolution);
  const auto kb = cell_of(b, resolution);
  if (!ka || !kb) return 0;
  CellWalk walk = CellWalk::between(a, b, *ka, *kb, resolution);
  const std::int32_t end[3] = {kb->x, kb->y, kb->z};
  std::int64_t remaining = 0;
  for (int i = 0; i < 3; ++i)
    remaining += std::llabs(static_cast<long long>(end[i]) - walk.cell(i));
  f(walk.cell());
  std::uint32_t visited = 1;
  for (; remaining > 0; --remaining, ++visited) {
    // The axis whose boundary comes first, among those not yet at their end cell.
    int axis = -1;
    for (int i = 0; i < 3; ++i) {
      if (walk.cell(i) != end[i] && (axis < 0 || walk.boundary(i) < walk.boundary(axis))) axis = i;
    }
    walk.advance(axis);
    f(walk.cell());
  }
  return visited;
}

}  // namespace cavemap::mapping
