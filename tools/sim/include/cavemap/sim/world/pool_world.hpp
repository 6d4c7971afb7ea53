#pragma once
// The pool of the thesis's trials (§3.3.1): DeNunzio Pool, Princeton, "a standard Olympic sized
// pool (25 meters by 50 meters) ... 5.3 meters deep in the area scanned and ... lined with
// ceramic tile". Every wall and the floor are tile, which mirrors sound: the source of the
// false "echo" walls of the thesis's Figure 19.
//
// Frame: x east across the 25 m width, y north along the 50 m length, z up, the water surface
// z = 0; the pool spans [0, 25] x [0, 50]. The floor profile (the thesis gives only the
// scanned end's depth; this one is ours, typical of a pool with a diving end):
//   y in [0, shallow_end_m]                    floor at -shallow_depth_m (2.0 m)
//   y in [shallow_end_m, deep_start_m]         a plane ramp
//   y in [deep_start_m, 50]                    floor at -deep_depth_m (5.3 m): the scanned end
// The walls are vertical and rise to the deck, deck_height_m above the water.
//
// The SDF is exact everywhere: the pool is the product of the floor profile (a polygon in the
// y-z plane) and the width (an interval in x), and the distance to a product of sets is exact.

#include "cavemap/sim/world/world.hpp"

namespace cavemap::sim::world {

struct PoolOptions {
  double width_m = 25.0;   // x, east
  double length_m = 50.0;  // y, north
  double deep_depth_m = 5.3;
  double shallow_depth_m = 2.0;
  double shallow_end_m = 18.0;  // the ramp starts here ...
  double deep_start_m = 32.0;   // ... and reaches the deep floor here
  double deck_height_m = 0.3;
  // DeNunzio Pool, Princeton NJ (approximate; only the GPS simulator uses it): the south-west
  // corner of the water at the surface.
  GeoPoint anchor{40.3454, -74.6517, -30.0};
};

class PoolWorld final : public World {
 public:
  explicit PoolWorld(PoolOptions options = {});

  [[nodiscard]] std::string_view name() const override { return "pool"; }
  [[nodiscard]] double wall_signed_distance(Vec3 p) const override;
  [[nodiscard]] Material wall_material_at(Vec3) const override { return Material::tile; }
  [[nodiscard]] Material surface_material() const override { return Material::water_surface_calm; }
  [[nodiscard]] Aabb truth_bounds() const override;
  [[nodiscard]] GeoPoint anchor() const override { return options_.anchor; }

  [[nodiscard]] const PoolOptions& options() const { return options_; }
  // The floor's height (negative) at a distance y along the pool.
  [[nodiscard]] double floor_z(double y) const;
  // The submerged area of the walls and floor (what sample_walls' areas add up to).
  [[nodiscard]] double wall_area_m2() const;

 private:
  PoolOptions options_;
};

}  // namespace cavemap::sim::world
