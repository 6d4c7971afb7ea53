#pragma once
// The sea cave of the thesis's field work (§3.3.2, Gozo, March 2012): "approximately 20 meters
// deep", a canyon "wide at the top and tap[ering] down towards the bottom ... divided
// vertically into two parts; the first extends from the bottom about one third of the way to
// the surface, is fairly narrow, and has steep walls. The second ... is a bit wider and has
// walls which slope downward from the surface. The bottom of the cave is covered with debris
// mostly consisting of broken off chunks of rock". The issue adds: some 60 m into the cliff,
// and a gentle bend.
//
// Frame: the origin is the middle of the cave mouth at the water surface. The cave runs into
// the island along a centre line: straight from the mouth for straight_m, then bending by
// bend_deg over bend_length_m, then straight to the back wall at length_m. Outside the mouth is
// the open sea: the cliff face (the plane through the mouth across the cave's first
// direction) and a seabed sloping away from its foot.
//
// The cross-section at distance s along the centre line, in (u across, z up), is a polygon:
//   floor (a shallow V, floor depth from depth_mouth_m to depth_end_m)
//   -> steep lower third (half-width half_width_floor_m -> half_width_lower_top_m)
//   -> a ledge out to half_width_shoulder_m
//   -> the upper part sloping up to half_width_surface_m at the surface, and on up the cliff.
// The right wall (looking into the cave) is `asymmetry` wider and the left as much narrower;
// towards the back the section narrows to end_taper of its width.
//
// Detail, deterministic for the seed: the walls are displaced by smooth noise (roughness_m,
// octaves of 4 m and 1 m), and the floor carries rubble: rounded, tilted blocks, partly buried,
// at rubble_per_m2.
//
// The SDF is exact for the smooth canyon (a product of the section polygon and the back wall
// along the centre line, to within the bend's and the taper's small distortion), the seabed
// and the blocks; the roughness makes it a close approximation, with lipschitz() bounding its
// slope so that sphere tracing stays safe.

#include <cstdint>
#include <vector>

#include "cavemap/sim/world/random.hpp"
#include "cavemap/sim/world/world.hpp"

namespace cavemap::sim::world {

struct CaveOptions {
  double length_m = 60.0;
  double mouth_heading_deg = 170.0;  // the cave's direction into the cliff at the mouth (true):
                                     // the caves are on Gozo's north coast, facing the sea
  double straight_m = 15.0;
  double bend_length_m = 30.0;
  double bend_deg = 25.0;  // positive: the cave turns to its right (clockwise seen from above)
  double depth_mouth_m = 20.0;
  double depth_end_m = 18.0;
  double half_width_floor_m = 1.8;
  double half_width_lower_top_m = 2.6;
  double ledge_rise_m = 0.6;
  double half_width_shoulder_m = 4.2;
  double half_width_surface_m = 8.0;
  double asymmetry = 0.1;
  double taper_start_m = 35.0;
  double end_taper = 0.7;
  double roughness_m = 0.25;
  double rubble_per_m2 = 0.35;
  double rubble_min_half_m = 0.15;  // block half-extents, uniform in size^2 between these
  double rubble_max_half_m = 0.8;
  double seabed_depth_m = 21.0;  // at the cliff's foot, outside the mouth
  double seabed_slope = 0.1;     // deeper by this per metre out to sea
  double sea_margin_m = 5.0;     // how much of the sea outside the mouth is ground truth
  std::uint64_t seed = 1;
  // The north coast of Gozo (approximate; only the GPS simulator uses it).
  GeoPoint anchor{36.0775, 14.2335, 45.0};
};

// A rubble block (for tests and for landing the ROV on the floor).
struct RubbleBlock {
  Vec3 centre;
  Vec3 half_extent;
  double rounding_m;
  double bounding_radius_m;
  double rot[3][3];  // world -> block axes
};

// Where a point is along the cave: distance s along the centre line from the mouth (negative
// outside), offset u across it (positive to the right looking into the cave), and the
// centre line's point and direction there.
struct CaveStation {
  double s_m = 0.0;
  double u_m = 0.0;
  Vec3 centre;     // on the centre line, z = 0
  Vec3 direction;  // unit, horizontal, into the cave
  double heading_deg = 0.0;
};

class CaveWorld final : public World {
 public:
  explicit CaveWorld(CaveOptions options = {});

  [[nodiscard]] std::string_view name() const override { return "cave"; }
  [[nodiscard]] double wall_signed_distance(Vec3 p) const override;
  [[nodiscard]] Material wall_material_at(Vec3 p) const override;
  [[nodiscard]] Material surface_material() const override { return Material::water_surface_rough; }
  [[nodiscard]] double lipschitz() const override { return lipschitz_; }
  [[nodiscard]] double trace_distance(Vec3 p) const override;
  [[nodiscard]] Aabb truth_bounds() const override { return bounds_; }
  // The cave from sea_margin_m outside its mouth to its back wall, and the cliff face up to
  // 3 m either side of the mouth.
  [[nodiscard]] bool in_truth_region(Vec3 p) const override;
  [[nodiscard]] GeoPoint anchor() const override { return options_.anchor; }

  [[nodiscard]] const CaveOptions& options() const { return options_; }
  [[nodiscard]] const std::vector<RubbleBlock>& rubble() const { return rubble_; }
  // The centre line: where p is along and across the cave.
  [[nodiscard]] CaveStation locate(Vec3 p) const;
  // locate()'s s and u alone, without its trigonometry: what the distance functions use.
  struct Along {
    double s, u;  // as CaveStation's s_m and u_m
  };
  [[nodiscard]] Along along(Vec3 p) const;
  // The centre line's point (z = 0) and direction at distance s from the mouth.
  [[nodiscard]] CaveStation at(double s_m) const;
  // The floor of the smooth section (no roughness, no rubble) at (s, u).
  [[nodiscard]] double floor_z(double s_m, double u_m) const;
  // The smooth section's half-width at height z (to the right if u_sign > 0).
  [[nodiscard]] double half_width(double s_m, double z, double u_sign) const;

 private:
  struct Parts {
    double canyon_smooth;  // open-space distances (positive in open space)
    double canyon;
    double sea;
    double rocks;
  };
  [[nodiscard]] Parts parts(Vec3 p, bool with_rocks) const;
  [[nodiscard]] double section_distance(double s, double u, double z) const;  // negative inside
  [[nodiscard]] double roughness(Vec3 p) const;
  [[nodiscard]] double rock_distance(Vec3 p, double no_need_beyond) const;
  void place_rubble();

  CaveOptions options_;
  double bend_rad_ = 0.0;
  double radius_m_ = 0.0;  // of the bend
  double sign_ = 1.0;      // of the bend
  Vec3 arc_start_, arc_centre_, arc_end_;
  Vec3 mouth_dir_, mouth_right_, end_dir_, end_right_;  // of the two straights
  ValueNoise rough1_, rough2_;                          // the roughness's octaves
  double lipschitz_ = 1.0;
  double smooth_lipschitz_ = 1.0;
  Aabb bounds_;
  std::vector<RubbleBlock> rubble_;
  // A 2-D grid over the rubble: each cell lists the blocks whose bounding circle reaches it.
  double grid_cell_m_ = 1.5;
  double grid_x0_ = 0.0, grid_y0_ = 0.0;
  long grid_nx_ = 0, grid_ny_ = 0;
  std::vector<std::vector<std::uint32_t>> grid_;
  double rubble_top_z_ = -1e9;
};

}  // namespace cavemap::sim::world
