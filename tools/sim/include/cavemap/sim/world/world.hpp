#pragma once
// A simulated world: ground truth the sonar model can ray-cast, in the local east-north-up frame
// (x east, y north, z up, metres; the water surface is z = 0).
//
// A world is an implicit surface: it answers "how far is the nearest wall from p?" (a signed
// distance function, SDF), and everything else is built on that one question:
//   - ray casting by sphere tracing (Hart 1996): step along the ray by the distance to the
//     nearest surface, which can never jump through one;
//   - the surface normal, the SDF's gradient;
//   - the distance of any map cell to the truth (the accuracy measure's precision);
//   - points on the true wall surface, each with the area it stands for (its coverage).
// docs/worlds.md says why an SDF rather than a mesh, and what it costs.
//
// Two surfaces bound the water: the walls (tile, rock, rubble, sand: what a map should show) and
// the water surface (a reflector the sonar sees, but not a wall). `wall_signed_distance` knows
// only the walls; `water_distance` adds the water surface.

#include <cstddef>
#include <cstdint>
#include <optional>
#include <string_view>
#include <vector>

#include "cavemap/mapping/vec3.hpp"
#include "cavemap/protocol/common/enum_names.hpp"

namespace cavemap::sim::world {

using mapping::Vec3;

// What a surface is made of: the echo model's reflectivity table is keyed by this.
enum class Material : std::uint8_t {
  tile,                 // glazed ceramic: smooth, a mirror to sound (the pool's echo walls)
  rock,                 // cave walls: rough, diffuse
  rubble,               // broken-off chunks on the cave floor: rougher still
  sand,                 // the open seabed outside the cave
  water_surface_calm,   // the pool's surface: an almost perfect mirror
  water_surface_rough,  // the sea's surface with swell: a weaker, blurred mirror
  count_,
};
inline constexpr std::size_t kMaterialCount = static_cast<std::size_t>(Material::count_);
inline constexpr EnumNames<Material, kMaterialCount> kMaterialNames{{{
    {Material::tile, "tile"},
    {Material::rock, "rock"},
    {Material::rubble, "rubble"},
    {Material::sand, "sand"},
    {Material::water_surface_calm, "water_surface_calm"},
    {Material::water_surface_rough, "water_surface_rough"},
}}};
static_assert(kMaterialNames.names_each_value_once(kMaterialCount));
[[nodiscard]] std::string_view to_string(Material m);
[[nodiscard]] constexpr bool is_water_surface(Material m) {
  return m == Material::water_surface_calm || m == Material::water_surface_rough;
}

struct Aabb {
  Vec3 lo, hi;
  [[nodiscard]] bool contains(Vec3 p) const {
    return p.x >= lo.x && p.x <= hi.x && p.y >= lo.y && p.y <= hi.y && p.z >= lo.z && p.z <= hi.z;
  }
};

// Where the local frame's origin is on Earth (WGS84), for the GPS simulator.
struct GeoPoint {
  double lat_deg = 0.0;
  double lon_deg = 0.0;
  double height_m = 0.0;  // ellipsoidal
};

struct Hit {
  double range_m = 0.0;  // along the ray from its origin
  Vec3 point;
  Vec3 normal;  // unit, pointing into the water
  Material material = Material::rock;
};

struct SurfaceSample {
  Vec3 point;      // on the wall surface (within 1 mm), below the water surface
  Vec3 normal;     // unit, pointing out of the wall
  double area_m2;  // the wall area this sample stands for (they add up to the wall's area)
  Material material;
};

struct CastOptions {
  double hit_epsilon_m = 1e-3;  // a ray "hits" when the surface is this close
  int max_steps = 2000;         // grazing rays take many small steps; past this, no hit
  // Over-relaxed sphere tracing (Keinert et al. 2014): steps of relaxation x the safe distance,
  // each kept only when the safe balls at both ends overlap (then the segment between is open
  // water), else taken back and made plainly. 1 is plain sphere tracing. The hit is the same
  // surface, found within the same tolerance, in fewer steps when rays graze a wall.
  double relaxation = 1.0;
};

class World {
 public:
  virtual ~World() = default;

  [[nodiscard]] virtual std::string_view name() const = 0;

  // Signed distance from p to the nearest wall: positive in open space (water, or air above
  // it), negative inside rock or tile. Never larger than the true distance times lipschitz().
  [[nodiscard]] virtual double wall_signed_distance(Vec3 p) const = 0;
  // The material of the wall nearest p.
  [[nodiscard]] virtual Material wall_material_at(Vec3 p) const = 0;
  // The water surface's material.
  [[nodiscard]] virtual Material surface_material() const = 0;
  // A bound on |grad wall_signed_distance| (1 for an exact SDF): the tracer divides steps by it.
  [[nodiscard]] virtual double lipschitz() const { return 1.0; }
  // The region whose walls are the ground truth (sampling, coverage): a box around it, and
  // the region itself (by default the box).
  [[nodiscard]] virtual Aabb truth_bounds() const = 0;
  [[nodiscard]] virtual bool in_truth_region(Vec3 p) const { return truth_bounds().contains(p); }
  [[nodiscard]] virtual GeoPoint anchor() const = 0;
  // A distance one may step from p in any direction without leaving the water: the tracer's
  // step. By default water_distance(p) / lipschitz(); a world with a cheaper or larger safe
  // bound may say so.
  [[nodiscard]] virtual double trace_distance(Vec3 p) const;

  // Unsigned distance to the nearest wall.
  [[nodiscard]] double wall_distance(Vec3 p) const;
  // Signed distance to the boundary of the water (walls and the water surface): positive in
  // water.
  [[nodiscard]] double water_distance(Vec3 p) const;
  // The material of the water boundary nearest p (a wall, or the water surface).
  [[nodiscard]] Material material_at(Vec3 p) const;
  // Unit gradient of water_distance (at a hit: the surface normal, pointing into the water).
  [[nodiscard]] Vec3 water_normal_at(Vec3 p) const;
  // Unit gradient of wall_signed_distance (pointing out of the wall).
  [[nodiscard]] Vec3 wall_normal_at(Vec3 p) const;

  // The first water boundary along origin + t * direction, 0 < t <= max_range (direction need
  // not be unit). nullopt: nothing within max_range, or the origin is not in water.
  [[nodiscard]] std::optional<Hit> cast(Vec3 origin, Vec3 direction, double max_range,
                                        const CastOptions& options = {}) const;
  // The same cast continued from origin + t0 * direction, for a caller that knows the segment
  // before t0 is open water (a bundle of nearly parallel rays stepped together, EchoModel): the
  // hit is the one cast() finds, its range measured from the origin. The origin is not checked.
  [[nodiscard]] std::optional<Hit> cast_from(Vec3 origin, Vec3 direction, double t0,
                                             double max_range,
                                             const CastOptions& options = {}) const;
  // The number of distance evaluations the last cast on this thread took (for benchmarks).
  [[nodiscard]] static int last_cast_steps();

  // Points on the submerged walls in the truth region: one per cube of a lattice of edge
  // `spacing_m` that the surface crosses (the projection of the cube's centre onto the surface,
  // kept when it lies in that cube). That is between 1 and sqrt(3) samples per spacing^2 of
  // wall (1 on a wall square to an axis, sqrt(3) on one at 45 degrees to all three), and each
  // sample carries the area it stands for, spacing^2 * max(|n_x|, |n_y|, |n_z|), so that the
  // areas add up to the wall area and an area-weighted coverage is unbiased.
  [[nodiscard]] std::vector<SurfaceSample> sample_walls(double spacing_m) const;
};

}  // namespace cavemap::sim::world
