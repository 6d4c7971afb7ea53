#pragma once
// The fan sensor model (docs/map.md, "The fan model"): a ping as what it really is, a 3-D beam
// narrow in the scan plane (about 3°) and wide across it (about 35°), read by the echo detector
// (echo_detector.hpp) into a near field, one confirmed return, and nothing after it.
//
// Per ping:
//  - free space over the whole fan, from the end of the near field to just before the return's
//    leading edge (to the end of the ping if there is no return), each cell weighted by the
//    two-way beam pattern at its direction; a direction stops at the first cell the map already
//    holds as confidently occupied (a wall is not carved through) and at the water surface
//    (nothing above it is water);
//  - occupied evidence "somewhere on the arc" at the return's range: one reflector among the
//    arc's cells, each cell's share (its posterior, summing to one over the arc) proportional to
//    the beam pattern there times what the map already says of the cell (its probability of
//    being occupied, sharpened by `prior_exponent`): cells other pings carved free get little,
//    cells other pings saw as walls get much. A cell with share w has its odds multiplied by
//    1 + (λ − 1)·w, λ the odds of a confirmed return (`return_p`). Directions shadowed by a
//    confident wall in front of the arc and cells above the water surface get no share;
//  - nothing in the near field and nothing after the return.
//
// Each cell is updated at most once per ping (occupied wins over free). Deterministic: the same
// rays in the same order into the same map give the same updates.

#include <cstdint>
#include <string>
#include <vector>

#include "cavemap/mapping/cell_key.hpp"
#include "cavemap/mapping/echo_detector.hpp"
#include "cavemap/mapping/log_odds.hpp"
#include "cavemap/mapping/placed_ray.hpp"

namespace cavemap::mapping {

struct FanParams {
  double in_plane_width_deg = 3.0;      // full width at −3 dB (one way)
  double out_of_plane_width_deg = 35.0;
  double free_p = 0.40;                 // a cell on the beam's axis seen as water
  double return_p = 0.90;               // the odds λ of a confirmed return, for its reflector
  double confident_p = 0.80;            // a cell this likely occupied stops free space
  double prior_exponent = 2.0;          // how strongly the map's belief shapes the arc's shares
  // The arc lies at the return's centre of power, ± this many metres (at least half a bin).
  double arc_half_depth_m = 0.05;
  // A return spread over more than this (metres) met a surface so obliquely that where it lies
  // in the beam is not known: free space up to it, but no occupied evidence (0: no limit).
  double max_return_extent_m = 0.0;
  int free_margin_bins = 1;             // free space stops this many bins before the return
  double max_range_m = 0.0;             // 0: the whole ping
  // Free space over ±this of the fan's elevation (0: the full out-of-plane half width).
  double free_half_width_deg = 0.0;
  // Occupied evidence over ±this of the in-plane width (0: the full in-plane half width).
  double occupied_in_plane_half_deg = 0.0;
  // Occupied evidence over ±this of the elevation (0: the full out-of-plane half width).
  double arc_half_width_deg = 0.0;
  // split: the arc's shares sum to one (one reflector somewhere); peak: the likeliest cell gets
  // the full update and the others in proportion.
  bool split_shares = true;
  // The arc's evidence goes to the elevation band of this full width (degrees) that holds the
  // most of the shares: the likeliest elevation of the reflector, not the whole arc (0: all).
  double elevation_band_deg = 0.0;
  double surface_margin_m = 0.2;  // nothing this close below the water surface is a wall
  // The occupancy a cell is believed to have before its first observation: most of a cave is
  // water, so a single weak return should not make a wall of a cell never seen before (0.5: no
  // prior, a cell's first evidence decides).
  double first_observation_p = 0.5;
  // The odds of a confirmed return for its reflector rise from return_p at the detection
  // threshold's floor to strong_return_p at strong_return_counts (linearly in counts).
  double strong_return_p = 0.0;      // 0: return_p for every return
  double strong_return_counts = 150.0;
  // The water surface as a mirror: a path that meets it goes on along its reflection (what a
  // beam sees "above the water" is the mirror image of what lies below). Off: it stops there.
  bool mirror_surface = true;
  EchoDetectorParams detection;
  friend bool operator==(const FanParams&, const FanParams&) = default;
};

[[nodiscard]] std::string validate(const FanParams& params);

// What one ping did, for statistics and tests.
struct FanPingStats {
  bool used = false;      // false: still learning the background, or blocked in the near field
  bool has_return = false;
  std::uint32_t free_cells = 0;
  std::uint32_t occupied_cells = 0;
  std::uint32_t sub_rays = 0;
};

// The map interface the model needs: get(CellKey) -> uint8 and update(CellKey, int).
class FanModel {
 public:
  // Throws std::invalid_argument if validate(params) is not empty or resolution is not positive.
  FanModel(FanParams params, LogOddsScale scale, double resolution_m);

  [[nodiscard]] const FanParams& params() const { return params_; }
  struct ArcCell {
    CellKey key;
    float density;  // beam pattern mass that fell into this cell
    float psi;      // the elevation it was met at (radians; a mean when met at several)
    int delta = 0;  // its update, once the shares are known
  };
  // The last ping's arc: its cells and their updates (tests, diagnostics).
  [[nodiscard]] const std::vector<ArcCell>& last_arc() const { return arc_; }
  [[nodiscard]] const EchoDetector& detector() const { return detector_; }

  // Reads the ping and updates the map; returns the number of cell updates.
  template <class Map>
  std::uint64_t integrate_into(const PlacedRay& ray, Map& map, FanPingStats* stats = nullptr) {
    return integrate_into(ray, map, map, stats);
  }
  // The same, judging the ping against `prior` (what is known of the walls and the water) and
  // writing into `target`: a second pass over a survey judges every ping against the first
  // pass's finished map (refinement, docs/map.md).
  template <class Prior, class Map>
  std::uint64_t integrate_into(const PlacedRay& ray, const Prior& prior, Map& target,
                               FanPingStats* stats = nullptr);

 private:
  struct Geometry;
  struct ScratchBrick {
    CellKey origin;
    std::uint8_t free_level[512];  // 0: none; else the largest pattern level that reached it
    bool arc[512];
  };

  // Cell lookups go through a type-erased reader so the traversal is compiled once.
  using Reader = std::uint8_t (*)(const void* map, CellKey key);
  // Reads the ping and works out every update into the scratch (arc_ and bricks_), reading the
  // map but not writing it. False: the ping carries no evidence.
  bool plan(const PlacedRay& ray, const void* map, Reader read, FanPingStats& stats);
  std::uint32_t trace(const Geometry& g, const void* map, Reader read);
  ScratchBrick& scratch_for(CellKey k);
  void clear_scratch();

  FanParams params_;
  LogOddsScale scale_;
  double resolution_;
  EchoDetector detector_;
  int free_delta_[17] = {};  // by pattern level (sixteenths)
  std::uint8_t confident_value_ = 255;
  double lambda_minus_1_ = 0.0;
  int prior_delta_ = 0;  // first_observation_p, in cell steps

  // Per-ping scratch, kept between pings to avoid allocation.
  std::vector<ScratchBrick> bricks_;
  std::vector<std::int32_t> brick_slots_;  // open addressing: index into bricks_, -1 empty
  std::vector<ArcCell> arc_;
  std::vector<double> block_range_;  // per fine direction: where it was blocked
  std::vector<double> share_scratch_;
};

template <class Prior, class Map>
std::uint64_t FanModel::integrate_into(const PlacedRay& ray, const Prior& prior, Map& map,
                                       FanPingStats* stats) {
  FanPingStats st;
  std::uint64_t updates = 0;
  const Reader read = [](const void* m, CellKey k) -> std::uint8_t {
    return static_cast<const Prior*>(m)->get(k);
  };
  if (plan(ray, &prior, read, st)) {
    const auto apply = [&](CellKey k, int delta) {
      if (prior_delta_ != 0 && map.get(k) == kUnknownCell) delta += prior_delta_;
      map.update(k, delta);
      ++updates;
    };
    for (const ArcCell& c : arc_) {
      if (c.delta != 0) apply(c.key, c.delta);
    }
    for (const ScratchBrick& b : bricks_) {
      for (int i = 0; i < 512; ++i) {
        if (b.free_level[i] == 0 || b.arc[i]) continue;
        apply({b.origin.x + (i & 7), b.origin.y + ((i >> 3) & 7), b.origin.z + (i >> 6)},
              free_delta_[b.free_level[i]]);
      }
    }
  }
  if (stats != nullptr) *stats = st;
  return updates;
}

}  // namespace cavemap::mapping
