#include "cavemap/sim/world/pool_world.hpp"

#include <array>
#include <cmath>

#include "sdf_shapes.hpp"

namespace cavemap::sim::world {
namespace {

// The polygon's top edge: far enough above the deck that nothing near the water sees it.
constexpr double kPolygonTop = 100.0;

}  // namespace

PoolWorld::PoolWorld(PoolOptions options) : options_(options) {}

double PoolWorld::floor_z(double y) const {
  const PoolOptions& o = options_;
  if (y <= o.shallow_end_m) return -o.shallow_depth_m;
  if (y >= o.deep_start_m) return -o.deep_depth_m;
  const double f = (y - o.shallow_end_m) / (o.deep_start_m - o.shallow_end_m);
  return -o.shallow_depth_m - f * (o.deep_depth_m - o.shallow_depth_m);
}

double PoolWorld::wall_signed_distance(Vec3 p) const {
  const PoolOptions& o = options_;
  // The pool's cross-section along its length (y, z), open at the top: inside is water or air.
  const std::array<sdf::Vec2, 6> section{{{0.0, kPolygonTop},
                                          {0.0, -o.shallow_depth_m},
                                          {o.shallow_end_m, -o.shallow_depth_m},
                                          {o.deep_start_m, -o.deep_depth_m},
                                          {o.length_m, -o.deep_depth_m},
                                          {o.length_m, kPolygonTop}}};
  const double in_section = sdf::polygon({p.y, p.z}, section);
  const double in_width = std::abs(p.x - o.width_m / 2.0) - o.width_m / 2.0;
  return -sdf::product(in_section, in_width);
}

Aabb PoolWorld::truth_bounds() const {
  const PoolOptions& o = options_;
  constexpr double margin = 0.5;  // so that every wall lies strictly inside
  return {{-margin, -margin, -o.deep_depth_m - margin},
          {o.width_m + margin, o.length_m + margin, 0.0}};
}

double PoolWorld::wall_area_m2() const {
  const PoolOptions& o = options_;
  const double ramp_len = o.deep_start_m - o.shallow_end_m;
  const double drop = o.deep_depth_m - o.shallow_depth_m;
  const double floor =
      o.width_m * (o.shallow_end_m + std::hypot(ramp_len, drop) + (o.length_m - o.deep_start_m));
  const double ends = o.width_m * (o.shallow_depth_m + o.deep_depth_m);
  // Each long side: the cross-section's area below the surface.
  const double side = o.shallow_depth_m * o.shallow_end_m +
                      ramp_len * (o.shallow_depth_m + o.deep_depth_m) / 2.0 +
                      o.deep_depth_m * (o.length_m - o.deep_start_m);
  return floor + ends + 2.0 * side;
}

}  // namespace cavemap::sim::world
