#pragma once
// How good is a map? The measure, against a world's ground truth:
//   coverage:  of the true wall surface, the fraction within two cells of an occupied cell;
//   precision: of the occupied cells, the fraction within two cells of a true surface.
// "Within two cells" is a Euclidean distance of tolerance_cells * cell size between a point
// of the true surface and an occupied cell's centre. Coverage is weighted by area (each
// surface sample carries the area it stands for, World::sample_walls), so it does not depend
// on how the sampling lattice meets the walls.
//
// The map side is plain: occupied cell centres and the cell size, given all at once or one by
// one (AccuracyMeter::add), so any map can be measured without this code knowing its type.
// Coverage looks cells up in a spatial hash of buckets one tolerance wide (27 buckets per
// surface sample, a handful of centres each); precision asks the world's distance function
// once per occupied cell. Both are linear in their inputs.

#include <array>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <span>
#include <string>
#include <unordered_map>
#include <vector>

#include <tl/expected.hpp>

#include "cavemap/sim/world/world.hpp"

namespace cavemap::sim::world {

struct TruthSurface {
  std::vector<SurfaceSample> samples;    // points on the true walls, each with its area
  std::function<double(Vec3)> distance;  // unsigned distance from any point to the true walls
  // Signed: negative inside a wall (behind it, as the sonar sees it). Optional: without it no
  // false positive is classed as behind a wall.
  std::function<double(Vec3)> signed_distance;
  double water_surface_z = 0.0;  // the worlds' water surface
  double spacing_m = 0.0;        // the sampling lattice's edge
};

// The truth of a world: its walls sampled at spacing_m, and its wall_distance. A spacing of
// at most the map's cell size keeps the sampling error (up to half a lattice diagonal, 0.87
// spacing) well inside the two-cell tolerance. The world must outlive the result. Sampling
// costs 10-15 s for the cave at 0.1 m on one core (docs/worlds.md): do it once per world.
[[nodiscard]] TruthSurface truth_of(const World& world, double spacing_m);

struct AccuracyOptions {
  double tolerance_cells = 2.0;
};

// The visible sets a truth sample may belong to (visibility.hpp).
inline constexpr std::uint8_t kVisibleInPlane = 1;
inline constexpr std::uint8_t kVisibleInFan = 2;

// Precision is also given at these distances from a wall (metres), beside the tolerance's.
inline constexpr std::array<double, 3> kPrecisionDistancesM = {0.2, 0.5, 1.0};

// Where the occupied cells that are not within the tolerance of a wall lie: the cause of a false
// positive, so that a regression names it.
struct FalsePositives {
  std::size_t above_water = 0;  // above the water surface (by more than the tolerance)
  std::size_t behind_wall = 0;  // inside a wall or below the floor: behind what the sonar saw
  std::size_t open_water = 0;   // in the water, away from every wall
};

struct AccuracyReport {
  double coverage = 0.0;   // 0..1, by area
  double precision = 0.0;  // 0..1; 0 for a map with no occupied cells (nothing it claims is
                           // right), as scikit-learn's zero_division default
  double tolerance_m = 0.0;
  double wall_area_m2 = 0.0;
  double covered_area_m2 = 0.0;
  std::size_t surface_samples = 0;
  std::size_t covered_samples = 0;
  std::size_t occupied_cells = 0;
  std::size_t precise_cells = 0;
  std::array<double, kPrecisionDistancesM.size()> precision_at{};  // at kPrecisionDistancesM
  FalsePositives false_positives;
  // Coverage of the walls a survey could have seen (visibility.hpp), when the meter was given
  // the visibility flags: in the scan planes, and over the whole fan. 0 when not.
  double coverage_in_plane = 0.0;
  double coverage_fan = 0.0;
  double in_plane_area_m2 = 0.0;
  double fan_area_m2 = 0.0;
};

class AccuracyMeter {
 public:
  // Errors: a cell size or tolerance that is not a positive finite number, a truth without a
  // distance function. The truth must outlive the meter.
  static tl::expected<AccuracyMeter, std::string> create(const TruthSurface& truth,
                                                         double cell_size_m,
                                                         AccuracyOptions options = {});

  // One occupied cell. Errors: a centre that is not finite, or farther than about 200 km
  // (2^20 tolerance buckets) from the origin.
  tl::expected<void, std::string> add(Vec3 centre);
  // Per truth sample, which visible sets it belongs to (SurfaceVisibility::flags()); kept by
  // reference, so it must outlive the meter. Without it, only the whole-world coverage.
  void set_visibility(const std::vector<std::uint8_t>* flags) { visibility_ = flags; }
  [[nodiscard]] AccuracyReport report() const;

 private:
  AccuracyMeter(const TruthSurface& truth, double cell_size_m, AccuracyOptions options);
  struct Entry {
    std::uint64_t bucket;
    Vec3 centre;
  };
  const TruthSurface* truth_;
  double tolerance_m_;
  std::vector<Entry> entries_;
  std::size_t precise_ = 0;
  std::array<std::size_t, kPrecisionDistancesM.size()> within_{};
  FalsePositives false_positives_;
  const std::vector<std::uint8_t>* visibility_ = nullptr;
};

// All at once. Errors as AccuracyMeter's, naming the first bad centre by its index.
[[nodiscard]] tl::expected<AccuracyReport, std::string> measure_accuracy(
    const TruthSurface& truth, std::span<const Vec3> occupied_centres, double cell_size_m,
    AccuracyOptions options = {});

}  // namespace cavemap::sim::world
