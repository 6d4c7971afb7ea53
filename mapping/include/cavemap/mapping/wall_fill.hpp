#pragma once
// Wall filling (thesis §2.5, Figures 11–13; docs/fill.md): from sparse sonar slices to walls.
//
// Per layer of cells across `axis` (horizontal layers by default), bottom to top:
//   1. cluster the cells at or above `threshold`, two cells being neighbours when their centres
//      are within `cluster_radius_m` (Figure 11, iteratively: the thesis's recursion overflows the
//      stack on a long wall);
//   2. pair clusters whose connecting vector V lies within `cutoff_angle_deg` of the tunnel
//      direction V* and is at most `max_gap_m` long, nearest first, each cluster taking at most
//      one partner ahead and one behind along V* (so a wall's clusters form a chain, and the
//      nearest cluster across a gorge, Figure 12, is rejected by the angle);
//   3. fill the quadrilateral between each pair's extreme cells across V (Figure 13, with its
//      slips fixed: the extremes are tracked, and the interpolation does not halve the value).
//
// The fill never touches measured evidence: it is written to a separate map (the fill layer)
// that holds only the filled cells, and a cell the measured map knows (any value but unknown) is
// never filled. A refill starts from the measured map again; exports show either or both
// (merge_fill() combines them, measured evidence first).
//
// V* is given, or estimated per segment from the occupied cells or from the ROV's track
// (tunnel_direction.hpp), so gently curving tunnels work.

#include <atomic>
#include <cstdint>
#include <functional>
#include <span>
#include <string>
#include <vector>

#include "cavemap/mapping/octree_map.hpp"
#include "cavemap/mapping/vec3.hpp"

namespace cavemap::mapping {

enum class FillAxis : std::uint8_t { x, y, z };
enum class FillInterpolation : std::uint8_t {
  linear,      // p = p1·(1 − i) + p2·i (the thesis's formula without its "/2")
  confidence,  // the linear value's log-odds scaled by exp(−d / confidence_length_m): weaker
               // mid-gap, d the distance to the nearer cluster along the pair
};
enum class DirectionSource : std::uint8_t {
  given,  // `direction`
  cells,  // principal axis of the occupied cells, per segment
  track,  // principal axis of the ROV's track, per segment (the track is passed to fill_walls)
};

struct FillParams {
  FillAxis axis = FillAxis::z;
  double threshold = 0.7;          // probability: cells at or above are wall evidence
  double cluster_radius_m = 0.15;  // 1.5 cells at 0.1 m: 8-connectivity
  double cutoff_angle_deg = 25.0;  // between V and V*
  double max_gap_m = 5.0;          // pairs further apart are not joined
  std::uint32_t min_cluster_cells = 1;
  FillInterpolation interpolation = FillInterpolation::linear;
  double confidence_length_m = 1.0;
  DirectionSource direction_source = DirectionSource::cells;
  Vec3 direction{0.0, 1.0, 0.0};   // V* when given (any length but zero)
  double segment_length_m = 12.0;  // the window of the estimated V*: at least twice the width
  friend bool operator==(const FillParams&, const FillParams&) = default;
};

// Why a parameter set cannot be used ("" when it can).
[[nodiscard]] std::string validate(const FillParams& p);

struct FillStats {
  std::uint64_t layers = 0;               // layers holding at least one wall cell
  std::uint64_t wall_cells = 0;           // cells at or above the threshold
  std::uint64_t clusters = 0;             // of at least min_cluster_cells
  std::uint64_t pairs = 0;                // joined
  std::uint64_t rejected_angle = 0;       // candidate pairs (within max_gap) outside the cut-off
  std::uint64_t rejected_taken = 0;       // within the cut-off, but a nearer partner came first
  std::uint64_t no_direction = 0;         // pairs skipped: V* (nearly) across the layers there
  std::uint64_t cells_filled = 0;         // cells in the fill layer
  std::uint64_t cells_measured_kept = 0;  // inside a quadrilateral but measured: left alone
  double seconds = 0.0;
};

class FillCancelled : public std::exception {
 public:
  [[nodiscard]] const char* what() const noexcept override { return "wall filling cancelled"; }
};

struct FillOptions {
  std::span<const Vec3> track;                // for DirectionSource::track
  const std::atomic<bool>* cancel = nullptr;  // checked between layers: throws FillCancelled
  bool brute_force_pairing = false;           // O(n²) candidate search (tests, benchmark)
  // Called after each layer with the fraction done (0..1], on the filling thread.
  std::function<void(double)> progress;
};

struct FillResult {
  OctreeMap fill;  // only the filled cells; unknown elsewhere; the measured map's parameters
  FillStats stats;
};

// Throws std::invalid_argument when validate(params) fails, or when the track source has no
// track.
[[nodiscard]] FillResult fill_walls(const MapSnapshot& measured, const FillParams& params,
                                    const FillOptions& options = {});

// Measured and filled in one map: each filled cell where the measured map is unknown.
[[nodiscard]] OctreeMap merge_fill(const MapSnapshot& measured, const MapSnapshot& fill);

}  // namespace cavemap::mapping
