#pragma once
// The per-layer steps of wall filling (wall_fill.hpp), exposed for tests and the benchmark.
//
// A layer is one plane of cells across the fill axis; in it a cell has integer coordinates
// (u, v), its centre at (u, v) and its square [u − ½, u + ½] × [v − ½, v + ½] (cell units).
// Axis z: (u, v) = (x, y); axis x: (y, z); axis y: (z, x) (right-handed in every case).

#include <cstdint>
#include <functional>
#include <vector>

#include "cavemap/mapping/cell_key.hpp"
#include "cavemap/mapping/wall_fill.hpp"

namespace cavemap::mapping::fill {

struct LayerCell {
  std::int32_t u = 0, v = 0;
  std::uint8_t value = 0;
};

struct Vec2 {
  double u = 0.0, v = 0.0;
  friend constexpr Vec2 operator+(Vec2 a, Vec2 b) { return {a.u + b.u, a.v + b.v}; }
  friend constexpr Vec2 operator-(Vec2 a, Vec2 b) { return {a.u - b.u, a.v - b.v}; }
  friend constexpr Vec2 operator*(Vec2 a, double s) { return {a.u * s, a.v * s}; }
};
[[nodiscard]] constexpr double dot(Vec2 a, Vec2 b) {
  return a.u * b.u + a.v * b.v;
}
[[nodiscard]] constexpr double cross(Vec2 a, Vec2 b) {
  return a.u * b.v - a.v * b.u;
}

// The layer's in-plane coordinates of a cell and back; the layer index is the axis coordinate.
struct LayerFrame {
  FillAxis axis = FillAxis::z;
  [[nodiscard]] std::int32_t layer_of(CellKey k) const;
  [[nodiscard]] LayerCell in_layer(CellKey k, std::uint8_t value) const;
  [[nodiscard]] CellKey key(std::int32_t layer, std::int32_t u, std::int32_t v) const;
  // The in-plane components of a 3-D vector.
  [[nodiscard]] Vec2 project(Vec3 d) const;
  // The out-of-plane component.
  [[nodiscard]] double normal(Vec3 d) const;
};

struct Cluster {
  std::vector<LayerCell> cells;
  Vec2 centroid;
  double mean_probability = 0.5;  // the average of its cells' probabilities (p_c, thesis §2.5)
};

// Step 1 (Figure 11): clusters of the cells, two cells being neighbours when their centres are
// at most radius_cells apart (1: 4-connectivity; √2: 8-connectivity; a tolerance of 1e-9 keeps
// √2 exact). Cells are given at or above the threshold already; clusters smaller than
// min_cells are dropped. Deterministic: clusters in order of their first cell in (v, u) order,
// cells in (v, u) order.
[[nodiscard]] std::vector<Cluster> cluster_layer(std::vector<LayerCell> cells, double radius_cells,
                                                 std::uint32_t min_cells,
                                                 const LogOddsScale& scale);

struct Pair {
  std::size_t first = 0, second = 0;  // cluster indices; second lies ahead of first along V*
};

struct PairingStats {
  std::uint64_t rejected_angle = 0, rejected_taken = 0, no_direction = 0;
};

// V* at a point of the layer (in-plane components; any length), or (0, 0) where the tunnel
// runs across the layer there and no pairing is possible.
using DirectionField2D = std::function<Vec2(Vec2 at)>;

// Step 2: the candidate pairs within max_gap_cells whose V is within the cut-off of V* (taken at
// the pair's midpoint), accepted nearest first, each cluster with at most one partner ahead and
// one behind along V*. brute_force: every pair of clusters is a candidate (the baseline);
// otherwise candidates come from a grid of max_gap-sized buckets. Both give the same pairs.
[[nodiscard]] std::vector<Pair> pair_clusters(const std::vector<Cluster>& clusters,
                                              const DirectionField2D& direction, double cutoff_deg,
                                              double max_gap_cells, bool brute_force,
                                              PairingStats& stats);

// Step 3's corners (Figure 13): for each cluster, its cells with the largest and the smallest
// offset across V (the perpendicular of first → second centroid). Returned in polygon order:
// first's max, second's max, second's min, first's min.
[[nodiscard]] std::vector<Vec2> pair_corners(const Cluster& first, const Cluster& second);

// The cells whose squares meet the convex hull of `corners` (conservative rasterisation, so a
// degenerate quadrilateral, a segment, still gives a connected line of cells); squares that only
// touch the hull's boundary are not counted. f(u, v) per cell, row by row.
template <class F>
void for_each_cell_in_polygon(const std::vector<Vec2>& corners, F&& f);

// The row spans behind for_each_cell_in_polygon: for each v from v_lo, the u range [lo, hi]
// (empty when lo > hi).
struct RowSpan {
  std::int32_t v = 0, lo = 0, hi = -1;
};
[[nodiscard]] std::vector<RowSpan> polygon_rows(const std::vector<Vec2>& corners);

template <class F>
void for_each_cell_in_polygon(const std::vector<Vec2>& corners, F&& f) {
  for (const RowSpan& r : polygon_rows(corners)) {
    for (std::int64_t u = r.lo; u <= r.hi; ++u) f(static_cast<std::int32_t>(u), r.v);
  }
}

// The interpolated cell value at `at` between two clusters (step 3). i is the position of `at`
// projected on first → second centroid, clamped to [0, 1]; gap_m the centroids' distance.
[[nodiscard]] std::uint8_t interpolate(const Cluster& first, const Cluster& second, Vec2 at,
                                       double resolution_m, const FillParams& params,
                                       const LogOddsScale& scale);

}  // namespace cavemap::mapping::fill
