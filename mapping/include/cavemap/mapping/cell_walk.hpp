#pragma once
// The cells a straight line crosses, in order: the 3-D DDA of Amanatides & Woo ("A Fast Voxel
// Traversal Algorithm for Ray Tracing", 1987), the traversal OctoMap's computeRayKeys uses. It is
// written once, here, for every model that walks the map: the fan model's sub-rays, the slice and
// laser models' chords (segment_cells.hpp) and the localisation's expected surface.
//
// The walk keeps, per axis, the path length t at which the line next crosses a cell boundary
// (t_max) and the length between two crossings (t_delta); each step moves into the neighbour
// across the boundary met first. Every cell whose interior the line passes through is visited
// once, each a face neighbour of the last. Where the line passes exactly through an edge or a
// corner, step() takes the later axis (z before y before x); the choice depends only on the
// input, so every walk is repeatable.
//
// step() is branch-free (the axis sequence along a ray is irregular, so a branch on it is
// mispredicted often, and it is on the hot path of every sensor model).

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <optional>

#include "cavemap/mapping/cell_key.hpp"
#include "cavemap/mapping/vec3.hpp"

namespace cavemap::mapping {

class CellWalk {
 public:
  // From `start` (metres), at path length t0, along `dir` (a unit vector: t is then in metres)
  // in cells of `resolution`. Nothing when start is not finite or beyond the key range.
  [[nodiscard]] static std::optional<CellWalk> along(Vec3 start, Vec3 dir, double t0,
                                                     double resolution) {
    const double inv = 1.0 / resolution;
    const double p[3] = {start.x * inv, start.y * inv, start.z * inv};
    std::int32_t cell[3];
    for (int a = 0; a < 3; ++a) {
      const double f = std::floor(p[a]);
      if (!(std::abs(f) < 2.0e9)) return std::nullopt;
      cell[a] = static_cast<std::int32_t>(f);
    }
    return CellWalk(p, cell, {dir.x, dir.y, dir.z}, resolution, t0);
  }
  // From a (in cell `from`) towards b (in cell `to`), t from 0 at a to 1 at b. An axis on which
  // the two cells agree is never stepped.
  [[nodiscard]] static CellWalk between(Vec3 a, Vec3 b, CellKey from, CellKey to,
                                        double resolution) {
    const double inv = 1.0 / resolution;
    const double p[3] = {a.x * inv, a.y * inv, a.z * inv};
    const std::int32_t cell[3] = {from.x, from.y, from.z};
    const Vec3 d{from.x == to.x ? 0.0 : (b.x - a.x) * inv, from.y == to.y ? 0.0 : (b.y - a.y) * inv,
                 from.z == to.z ? 0.0 : (b.z - a.z) * inv};
    return CellWalk(p, cell, d, 1.0, 0.0);
  }

  [[nodiscard]] CellKey cell() const { return {cell_[0], cell_[1], cell_[2]}; }
  [[nodiscard]] std::int32_t cell(int axis) const { return cell_[axis]; }
  // The path length at which the line leaves the current cell across a boundary of `axis`
  // (infinity: never).
  [[nodiscard]] double boundary(int axis) const { return t_max_[axis]; }
  // The path length at which the line leaves the current cell.
  [[nodiscard]] double exit() const { return std::min(std::min(t_max_[0], t_max_[1]), t_max_[2]); }

  // Into the neighbour across `axis`.
  void advance(int axis) {
    cell_[axis] += step_[axis];
    t_max_[axis] += t_delta_[axis];
  }
  // Into the next cell along the line: across the boundary met first.
  void step() { take(next()); }

  // The step out of the current cell, worked out once: which axis it crosses, and the path
  // length at which it does (exit()'s value). A walk that needs both calls next(), then take().
  struct Next {
    bool x, y, z;
    double exit;
  };
  [[nodiscard]] Next next() const {
    const bool x_before_y = t_max_[0] < t_max_[1];
    const bool x = x_before_y && t_max_[0] < t_max_[2];
    const bool y = !x_before_y && t_max_[1] < t_max_[2];
    const bool z = !x && !y;
    // The boundary crossed is the first one met: its t equals min(t_max) (ties are equal values).
    return {x, y, z, x ? t_max_[0] : (y ? t_max_[1] : t_max_[2])};
  }
  // Written out per axis, so that the walk's state stays in registers.
  void take(Next n) {
    // Adding zero to the axes not taken leaves them exactly as they are (no t_max is −0).
    cell_[0] += n.x ? step_[0] : 0;
    cell_[1] += n.y ? step_[1] : 0;
    cell_[2] += n.z ? step_[2] : 0;
    t_max_[0] += n.x ? t_delta_[0] : 0.0;
    t_max_[1] += n.y ? t_delta_[1] : 0.0;
    t_max_[2] += n.z ? t_delta_[2] : 0.0;
  }

 private:
  // p: the start in cell units, in cell `cell`; d: the direction, so that t advances by
  // `scale` / |d[a]| per cell along axis a; t0: the path length at p.
  CellWalk(const double (&p)[3], const std::int32_t (&cell)[3], Vec3 d, double scale, double t0) {
    constexpr double kNever = std::numeric_limits<double>::infinity();
    const double dv[3] = {d.x, d.y, d.z};
    for (int a = 0; a < 3; ++a) {
      cell_[a] = cell[a];
      if (dv[a] > 0.0) {
        step_[a] = 1;
        t_max_[a] = t0 + (cell[a] + 1.0 - p[a]) * scale / dv[a];
        t_delta_[a] = scale / dv[a];
      } else if (dv[a] < 0.0) {
        step_[a] = -1;
        t_max_[a] = t0 + (p[a] - cell[a]) * scale / -dv[a];
        t_delta_[a] = scale / -dv[a];
      } else {
        step_[a] = 0;
        t_max_[a] = kNever;
        t_delta_[a] = kNever;
      }
    }
  }

  std::int32_t cell_[3];
  std::int32_t step_[3];
  double t_max_[3];
  double t_delta_[3];
};

// The cells along the unit vector `dir` from `start` (at path length t0) to path length t1:
// visit(key, t_in, t_out) per cell, with the path lengths at which it is entered and left
// (clipped to [t0, t1]), until it returns false. Returns false if visit stopped the walk; true
// otherwise, also when start is not finite or beyond the key range (nothing is visited then).
template <class Visit>
bool walk_cells(Vec3 start, Vec3 dir, double t0, double t1, double resolution, Visit&& visit) {
  const auto along = CellWalk::along(start, dir, t0, resolution);
  if (!along) return true;
  CellWalk walk = *along;
  // Three axes: at most three cell boundaries per cell length along the path, and a margin, so
  // rounding can never make the walk run on.
  const int max_steps = static_cast<int>((t1 - t0) * (1.0 / resolution) * 3.0) + 4;
  double t_in = t0;
  for (int s = 0; s < max_steps && t_in < t1; ++s) {
    const CellWalk::Next next = walk.next();
    const double t_out = std::min(next.exit, t1);
    if (!visit(walk.cell(), t_in, t_out)) return false;
    walk.take(next);
    t_in = t_out;
  }
  return true;
}

}  // namespace cavemap::mapping
