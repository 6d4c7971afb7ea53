#pragma once
// The cells a straight segment crosses: a 3-D DDA (Amanatides & Woo 1987, the traversal OctoMap's
// computeRayKeys uses), in cell units.
//
// Every cell whose interior the segment passes through is visited exactly once, in order from a
// to b, each one a face neighbour of the last. Where the segment passes exactly through an edge
// or a corner, one of the touching cells is taken; the choice depends only on the input, so the
// traversal is deterministic. The number of steps is fixed in advance (the Manhattan distance
// between the end cells) and no axis ever steps past its end cell, so rounding can neither loop
// nor overshoot.

#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <limits>

#include "cavemap/mapping/cell_key.hpp"
#include "cavemap/mapping/vec3.hpp"

namespace cavemap::mapping {

// Calls f(CellKey) for each cell crossed by the segment a–b (metres). Returns the number of cells
// visited; 0 if an end point is not finite or outside the key range.
template <class F>
std::uint32_t for_each_cell_on_segment(Vec3 a, Vec3 b, double resolution, F&& f) {
  const auto ka = cell_of(a, resolution);
  const auto kb = cell_of(b, resolution);
  if (!ka || !kb) return 0;
  const double inv = 1.0 / resolution;
  const double p[3] = {a.x * inv, a.y * inv, a.z * inv};
  const double d[3] = {(b.x - a.x) * inv, (b.y - a.y) * inv, (b.z - a.z) * inv};
  std::int32_t cell[3] = {ka->x, ka->y, ka->z};
  const std::int32_t end[3] = {kb->x, kb->y, kb->z};
  std::int32_t step[3];
  double t_max[3], t_delta[3];
  std::int64_t remaining = 0;
  constexpr double kNoCrossing = std::numeric_limits<double>::infinity();
  for (int i = 0; i < 3; ++i) {
    step[i] = end[i] > cell[i] ? 1 : end[i] < cell[i] ? -1 : 0;
    remaining += std::llabs(static_cast<long long>(end[i]) - cell[i]);
    if (step[i] == 0 || d[i] == 0.0) {
      t_max[i] = kNoCrossing;
      t_delta[i] = kNoCrossing;
      continue;
    }
    const double boundary = static_cast<double>(cell[i]) + (step[i] > 0 ? 1.0 : 0.0);
    t_max[i] = (boundary - p[i]) / d[i];
    t_delta[i] = static_cast<double>(step[i]) / d[i];
  }
  f(CellKey{cell[0], cell[1], cell[2]});
  std::uint32_t visited = 1;
  for (; remaining > 0; --remaining, ++visited) {
    // The axis whose boundary comes first, among those not yet at their end cell.
    int axis = -1;
    double best = kNoCrossing;
    for (int i = 0; i < 3; ++i) {
      if (cell[i] != end[i] && (axis < 0 || t_max[i] < best)) {
        axis = i;
        best = t_max[i];
      }
    }
    cell[axis] += step[axis];
    t_max[axis] += t_delta[axis];
    f(CellKey{cell[0], cell[1], cell[2]});
  }
  return visited;
}

}  // namespace cavemap::mapping
