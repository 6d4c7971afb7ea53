#pragma once
// The fan sensor model (docs/map.md, "The fan model"): a ping read as a 3-D beam, narrow in the
// scan plane and wide across it, by the echo detector (echo_detector.hpp) into a near field, a
// first confirmed return, perhaps a second, separate one, and nothing after them.
//
// Per ping:
//  - nothing in the near field, and nothing after the return: what follows the first wall is
//    the same wall seen off axis (the wide beam's range tails), multipath ghosts behind it and
//    its acoustic shadow;
//  - but a second return, separated from the first by bins below the threshold, gets an arc of
//    its own, its odds' change scaled by second_return_weight: the first return is the nearest
//    thing anywhere in the fan (the floor at its lower edge, for a landed head) and the wall on
//    the axis can come after it. The first one's change is then scaled by
//    first_before_second_weight. Nothing between the two is carved;
//  - free space from the end of the near field to just before the return's leading edge (to the
//    end of the ping without a return), over the beam's in-plane width and ±free_half_width_deg
//    of its elevation, each cell weighted by the two-way beam pattern at its direction;
//  - occupied evidence on the arc at the return's centre of power: the cells at that range over
//    ±half the modelled out-of-plane width and ±occupied_in_plane_half_deg in plane, each with a
//    share proportional to the beam pattern there times what the map already believes of the
//    cell (its probability of being occupied, to the power prior_exponent), the likeliest cell
//    getting the full update: cells other pings carved free get little, cells other pings saw as
//    walls get much. A cell with share w has its odds multiplied by 1 + (λ − 1)·w, λ the odds of
//    a return of that strength being a wall (return_p at the detection floor rising to
//    strong_return_p at strong_return_counts);
//  - a wall met obliquely lies at a range that changes across the beam: with the wall's slope
//    (the ray's reading, measured against the previous ping of the scan: ping_reader.hpp) the
//    arc's range follows it across the in-plane width, and free space goes on up to it on the
//    beam's far side (free_along_slope) rather than stopping before the near side's echo;
//  - a direction of the arc whose path does not end in known water (support_depth_m before the
//    arc, a cell other pings carved free) has its share scaled by unsupported_share: the part of
//    the fan under the floor or inside the rock is an unlikely way for the echo to have come;
//  - a cell observed for the first time starts from first_observation_p: most of a cave is
//    water, so one weak return does not make a wall of a cell no ping saw before;
//  - a direction stops at the first cell the map already holds as confidently occupied, from the
//    head on (a known wall is neither carved nor looked through, even inside the near field),
//    and the water surface (PlacedRay::water_surface_z) is a mirror: a path that meets it goes
//    on along its reflection, so what the beam sees "above the water" is placed where it really
//    is, below; nothing within surface_margin_m below the surface becomes a wall.
//
// Why free space is not carved over the whole 35° beam, and the modelled fan is narrower than
// the head's: measured on the simulated surveys (docs/accuracy.md), free space over the whole
// fan erases walls and floors met at grazing incidence, which return nothing the detector can
// see, and occupied evidence over the whole arc puts its lower part inside the floor near a
// landed head, where no later ping can carve it.
//
// Each cell is updated at most once per ping (occupied wins over free). Deterministic: the same
// rays in the same order into the same map give the same updates.

#include <algorithm>
#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "cavemap/mapping/cell_key.hpp"
#include "cavemap/mapping/echo_detector.hpp"
#include "cavemap/mapping/log_odds.hpp"
#include "cavemap/mapping/ping_reader.hpp"
#include "cavemap/mapping/placed_ray.hpp"

namespace cavemap::mapping {

struct FanParams {
  // The beam: full widths at −3 dB one way (the Micron's are about 3° by 35°); the modelled fan
  // spans ±half the out-of-plane width.
  double in_plane_width_deg = 3.0;
  double out_of_plane_width_deg = 20.0;
  double free_half_width_deg = 1.5;         // free space over ±this of elevation
  double occupied_in_plane_half_deg = 0.9;  // occupied evidence over ±this in plane
  double free_p = 0.40;                     // a cell on the beam's axis seen as water
  double return_p = 0.55;                   // a return at the detection floor is this likely a wall
  double strong_return_p = 0.92;            // ... rising to this at strong_return_counts
  double strong_return_counts = 160.0;
  double first_observation_p = 0.335;  // a cell's belief before its first observation
  double confident_p = 0.80;           // a cell this likely occupied stops a direction
  double prior_exponent = 2.0;         // how strongly the map's belief shapes the shares
  // The arc lies at the return's centre of power plus arc_offset_m, ± arc_half_depth_m (at
  // least half a bin). The off-axis part of the fan meets a wall facing the head later than the
  // axis, so the centre of power lies a little behind the nearest reflector: about half a
  // pulse length (the Micron's is 0.11 m) nearer puts the arc on it.
  double arc_half_depth_m = 0.05;
  double arc_offset_m = -0.05;
  // A direction of the arc whose path, support_depth_m before the arc, is not in a cell the map
  // holds as water gets this share of the beam pattern's weight (1: every direction alike).
  // Where other pings carved the water the echo can have come from, the evidence goes there;
  // the path under the floor of a landed head, into rock no ping can carve, gets less.
  double unsupported_share = 0.4;
  double support_depth_m = 0.3;
  int free_margin_bins = 1;  // free space stops this many bins before the return
  // A ping without a return carves free space only this far: a wall met at grazing incidence
  // can echo below the threshold, and free space carried to the end of the ping would cut
  // through it and whatever lies behind.
  double free_without_return_m = 3.0;
  double max_range_m = 0.0;       // 0: the whole ping
  double surface_margin_m = 0.2;  // nothing this close below the water surface is a wall
  bool mirror_surface = true;     // off: a path that meets the surface stops there
  // A second return (detection.max_returns 2) puts evidence on its own arc, its odds' change
  // scaled by this (0: ignored).
  double second_return_weight = 0.6;
  // A first return followed by a second has its odds' change scaled by this: in a tunnel the
  // fan's edge meets the floor or the ceiling before the axis meets the wall, so such a first
  // return is less likely the wall the arc puts most of its evidence on (1: as any return).
  double first_before_second_weight = 0.45;
  // The wall's slope across the beam (the ray's reading, ping_reader.hpp): a wall met obliquely
  // lies at a range that changes across the beam's in-plane width, so the arc follows it instead
  // of lying at one range. Measured up to a wall at this incidence (0: off), against a previous
  // ping at most slope_max_gap_s earlier.
  double slope_max_incidence_deg = 75.0;
  double slope_max_gap_s = 1.0;
  bool free_along_slope = true;  // free space, too, up to the sloping wall
  EchoDetectorParams detection;
  friend bool operator==(const FanParams&, const FanParams&) = default;
};

[[nodiscard]] std::string validate(const FanParams& params);

// The wall slope's settings among the fan model's: what the ping reader that reads its pings
// (the ray road, the localiser, the model itself) is made with.
[[nodiscard]] inline WallSlopeParams wall_slope_params(const FanParams& p) {
  return {p.slope_max_incidence_deg, p.slope_max_gap_s};
}

// What one ping did, for statistics and tests.
struct FanPingStats {
  bool used = false;  // false: still learning the background, or blocked in the near field
  bool has_return = false;
  std::uint32_t free_cells = 0;
  std::uint32_t occupied_cells = 0;
  std::uint32_t sub_rays = 0;
};

// The map interface the model needs: get(CellKey) -> uint8 and update(CellKey, int). A prior
// with 8-cell bricks may also offer brick_cells(BrickKey) -> const uint8* (the brick's 512 cells,
// x fastest; null where every cell is unknown): the model then reads a brick at a time instead
// of 512 get() calls (the octree map does).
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
  [[nodiscard]] const EchoDetector& detector() const { return reader_.detector(); }
  // The wall slope the last ping's arc followed (m per radian of in-plane angle; 0: none).
  [[nodiscard]] double last_wall_slope() const { return last_slope_; }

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
    // The cells whose free_level is set, in the order they were reached: the ping's writes and
    // counts visit these, not all 512 cells of a brick the trace crossed at a corner.
    std::uint16_t touched[512];
    std::uint16_t touched_count;
    void touch(int index, int level) {
      std::uint8_t& lv = free_level[index];
      if (lv == 0) touched[touched_count++] = static_cast<std::uint16_t>(index);
      lv = std::max(lv, static_cast<std::uint8_t>(level));
    }
  };

  // Cell lookups go through a type-erased reader so the traversal is compiled once. It is asked
  // for a block of 8³ cells at a time (from `origin`, a multiple of 8 on every axis, x fastest):
  // the map's own brick where it keeps its cells so, otherwise a copy made into `copy`; nullptr
  // where the map knows none of them. A sub-ray crosses several cells of each block it enters.
  using Reader = const std::uint8_t* (*)(const void* map, CellKey origin, std::uint8_t* copy);
  class CellReader;
  // Reads the ping and works out every update into the scratch (arc_ and bricks_), reading the
  // map but not writing it. False: the ping carries no evidence.
  bool plan(const PlacedRay& ray, const void* map, Reader read, FanPingStats& stats);
  std::uint32_t trace(const Geometry& g, CellReader& read);
  // Shares one return's evidence over its arc's cells (merged per cell) into their deltas.
  void share_arc(std::vector<ArcCell>& arc, const EchoReturn& echo, double weight,
                 CellReader& cells, FanPingStats& st);
  ScratchBrick& scratch_for(CellKey k);
  void clear_scratch();

  FanParams params_;
  LogOddsScale scale_;
  double resolution_;
  PingReader reader_;        // for rays that do not carry their reading
  int free_delta_[17] = {};  // by pattern level (sixteenths)
  std::uint8_t confident_value_ = 255;
  int prior_delta_ = 0;  // first_observation_p, in cell steps

  // Per-ping scratch, kept between pings to avoid allocation.
  std::vector<ScratchBrick> bricks_;
  std::vector<std::int32_t> brick_slots_;  // open addressing: index into bricks_, -1 empty
  std::vector<ArcCell> arc_;
  std::vector<ArcCell> second_arc_;
  std::vector<double> block_range_;  // per fine direction: where it was blocked
  std::vector<double> share_scratch_;
  std::array<std::uint8_t, 512> read_copy_{};  // the reader's copy of a block (maps without bricks)
  double last_slope_ = 0.0;
};

template <class Prior, class Map>
std::uint64_t FanModel::integrate_into(const PlacedRay& ray, const Prior& prior, Map& map,
                                       FanPingStats* stats) {
  FanPingStats st;
  std::uint64_t updates = 0;
  const Reader read = [](const void* m, CellKey origin, std::uint8_t* copy) {
    const Prior& p = *static_cast<const Prior*>(m);
    if constexpr (requires {
                    requires Prior::kBrickLog2 == 3;
                    p.brick_cells(Prior::Geometry::brick_of(origin));
                  }) {
      return p.brick_cells(Prior::Geometry::brick_of(origin));
    } else {
      for (int i = 0; i < 512; ++i) {
        copy[i] = p.get({origin.x + (i & 7), origin.y + ((i >> 3) & 7), origin.z + (i >> 6)});
      }
      return static_cast<const std::uint8_t*>(copy);
    }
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
      if constexpr (requires(CellKey o) {
                      requires Map::kBrickLog2 == 3;
                      map.brick_cells(Map::Geometry::brick_of(o));
                      map.brick_for_write(Map::Geometry::brick_of(o));
                    }) {
        // A brick at a time: one look-up for the brick, then its cells directly. The brick is
        // made writable (copied if shared, allocated if absent) only at its first non-zero
        // update, as update() would.
        const auto key = Map::Geometry::brick_of(b.origin);
        const std::uint8_t* now = map.brick_cells(key);
        std::uint8_t* cells = nullptr;
        const LogOddsScale& scale = map.scale();
        for (int j = 0; j < b.touched_count; ++j) {
          const int i = b.touched[j];
          if (b.arc[i]) continue;
          const std::uint8_t v = cells != nullptr ? cells[i]
                                 : now != nullptr ? now[i]
                                                  : kUnknownCell;
          int delta = free_delta_[b.free_level[i]];
          if (prior_delta_ != 0 && v == kUnknownCell) delta += prior_delta_;
          ++updates;
          if (delta == 0) continue;
          if (cells == nullptr) cells = map.brick_for_write(key);
          cells[i] = scale.apply(cells[i], delta);
        }
      } else {
        for (int j = 0; j < b.touched_count; ++j) {
          const int i = b.touched[j];
          if (b.arc[i]) continue;
          apply({b.origin.x + (i & 7), b.origin.y + ((i >> 3) & 7), b.origin.z + (i >> 6)},
                free_delta_[b.free_level[i]]);
        }
      }
    }
  }
  if (stats != nullptr) *stats = st;
  return updates;
}

}  // namespace cavemap::mapping
