#pragma once
// Integer cell coordinates of the occupancy grid, and the conversions to and from metres.
//
// Cell (i, j, k) covers [i·res, (i+1)·res) × [j·res, ...) × [k·res, ...) in the local frame: the
// lattice is aligned to the frame's origin, so cell centres sit at (i + ½)·res. This is also
// OctoMap's lattice (docs/method.md, "OctoMap's lattice and files": key = floor(coord / res) +
// 32768), so an export needs only the key offset, no resampling.

#include <cmath>
#include <cstdint>
#include <limits>
#include <optional>

#include "cavemap/mapping/vec3.hpp"

namespace cavemap::mapping {

struct CellKey {
  std::int32_t x = 0, y = 0, z = 0;
  friend constexpr bool operator==(CellKey, CellKey) = default;
};

// Lexicographic order (z, y, x): the order cells are stored in a brick.
[[nodiscard]] constexpr bool operator<(CellKey a, CellKey b) {
  if (a.z != b.z) return a.z < b.z;
  if (a.y != b.y) return a.y < b.y;
  return a.x < b.x;
}

// The cell containing a point; nullopt when the point is not finite or lies beyond the 32-bit
// key range (±2^31 cells, about ±214,000 km at 0.1 m: a position that far out is a pose bug,
// and is refused rather than wrapped).
[[nodiscard]] inline std::optional<CellKey> cell_of(Vec3 p, double resolution) {
  const double inv = 1.0 / resolution;
  const double fx = std::floor(p.x * inv), fy = std::floor(p.y * inv), fz = std::floor(p.z * inv);
  constexpr double lo = static_cast<double>(std::numeric_limits<std::int32_t>::min());
  constexpr double hi = static_cast<double>(std::numeric_limits<std::int32_t>::max());
  // Written so that NaN fails every comparison and is refused.
  if (!(fx >= lo && fx <= hi && fy >= lo && fy <= hi && fz >= lo && fz <= hi)) return std::nullopt;
  return CellKey{static_cast<std::int32_t>(fx), static_cast<std::int32_t>(fy),
                 static_cast<std::int32_t>(fz)};
}

// The centre of a cell, in metres.
[[nodiscard]] constexpr Vec3 center_of(CellKey k, double resolution) {
  return {(static_cast<double>(k.x) + 0.5) * resolution,
          (static_cast<double>(k.y) + 0.5) * resolution,
          (static_cast<double>(k.z) + 0.5) * resolution};
}

}  // namespace cavemap::mapping
