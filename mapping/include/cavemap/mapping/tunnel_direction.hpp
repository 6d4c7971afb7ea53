#pragma once
// The tunnel direction V* for wall filling (docs/fill.md), in a layer's (u, v) cell coordinates
// (fill_layer.hpp).
//
// The thesis takes V* from the user and leaves estimating it, and curved tunnels, as future work
// (§5). Here it may also be estimated per segment: the principal axis of the points (the occupied
// cells projected on the layer plane, or the ROV's track densified) within the 3×3 tiles around
// the query point, tiles being half a segment wide. Moments are additive, so the field costs one
// pass over the points and nine tile lookups per query. A window must be longer than about twice
// the tunnel's width, or the spread across the tunnel (the far wall, the floor) outweighs the
// spread along it; where the window holds too little the whole set's axis is used.

#include <cstdint>
#include <span>
#include <unordered_map>
#include <vector>

#include "cavemap/mapping/fill_layer.hpp"

namespace cavemap::mapping::fill {

class DirectionField {
 public:
  // The same V* everywhere.
  [[nodiscard]] static DirectionField constant(Vec2 direction);
  // Per-segment principal axes of `points` (tile_cells: a tile's side, in cells; > 0).
  [[nodiscard]] static DirectionField from_points(std::span<const Vec2> points, double tile_cells);

  // V* at p (unit length, either sign), or (0, 0) where it is undefined (no spread at all, or a
  // constant direction across the layer).
  [[nodiscard]] Vec2 at(Vec2 p) const;

  // Points along a polyline no further apart than `step` (a track sampled now and then covers
  // its segments evenly).
  [[nodiscard]] static std::vector<Vec2> densify(std::span<const Vec2> polyline, double step);

 private:
  struct Moments {
    double n = 0, su = 0, sv = 0, suu = 0, suv = 0, svv = 0;  // relative to the tile's origin
    void add(Vec2 d) {
      n += 1;
      su += d.u;
      sv += d.v;
      suu += d.u * d.u;
      suv += d.u * d.v;
      svv += d.v * d.v;
    }
    // These moments as if taken relative to an origin `o` lower (p − o = d + shift).
    void add_shifted(const Moments& m, Vec2 shift);
  };
  [[nodiscard]] static Vec2 principal_axis(const Moments& m);
  [[nodiscard]] static std::uint64_t tile_key(std::int64_t tu, std::int64_t tv);

  bool constant_ = true;
  Vec2 direction_;
  double tile_ = 1.0;
  std::unordered_map<std::uint64_t, Moments> tiles_;
  Vec2 global_axis_;
};

}  // namespace cavemap::mapping::fill
