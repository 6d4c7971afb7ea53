// The fan model (fan_model.hpp) on a head 5 m deep looking along +x in a horizontal scan plane
// (the beam wide in z), at a flat wall 10 m away: which cells become water, which become wall
// and by how much, what the map already knows, the water surface, and its configuration.
//
// The map is 0.1 m cells at the default scale (1/32 nat a step). Expected updates are worked out
// from the documented parameters:
//   free space on the axis, free_p 0.40:         logit(0.40) · 32 = −12.97 → −13 steps
//   a return of peak 150 counts: p = 0.55 + (150 − 60)/(160 − 60) · (0.92 − 0.55) = 0.883,
//                                                 logit(0.883) · 32 = 64.7 → 65 steps
//   peak 200 (beyond strong_return_counts), p = 0.92: 78.1 → 78; peak 60 (the floor), 0.55: 6
//   first_observation_p 0.335:                   logit(0.335) · 32 = −21.9 → −22 steps
//   a second return of peak 150, second_return_weight 0.6: odds 0.883/0.117 = 7.547,
//                                                 ln(1 + 0.6 · 6.547) · 32 = 51.0 → 51 steps,
//   and the first return before it, first_before_second_weight 0.6: the same 51 steps
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <functional>
#include <limits>
#include <map>
#include <nlohmann/json.hpp>
#include <optional>
#include <set>
#include <stdexcept>
#include <vector>

#include "cavemap/mapping/fan_config.hpp"
#include "cavemap/mapping/fan_model.hpp"
#include "cavemap/mapping/sonar_model.hpp"

namespace cavemap::mapping {
namespace {

constexpr double kRes = 0.1;
constexpr double kDeg = 3.14159265358979323846 / 180.0;
const Vec3 kHead{0.0, 0.05, -5.05};  // on a cell face in x, at a cell centre in y and z

// A map of cells by key that records the updates of the last ping.
struct TestMap {
  LogOddsScale scale;
  std::map<CellKey, std::uint8_t> cells;
  std::vector<std::pair<CellKey, int>> updates;

  [[nodiscard]] std::uint8_t get(CellKey k) const {
    const auto it = cells.find(k);
    return it == cells.end() ? kUnknownCell : it->second;
  }
  void update(CellKey k, int delta) {
    auto [it, fresh] = cells.try_emplace(k, kUnknownCell);
    it->second = scale.apply(it->second, delta);
    updates.emplace_back(k, delta);
  }
  void set(CellKey k, std::uint8_t v) { cells[k] = v; }
};

Vec3 centre(CellKey k) {
  return {(k.x + 0.5) * kRes, (k.y + 0.5) * kRes, (k.z + 0.5) * kRes};
}

// A return of `peak` counts with its leading edge at `first_bin` and its centre of power in
// the middle of that bin.
PingReading reading_with_return(int first_bin, std::uint8_t peak, int near_field_bins = 8) {
  PingReading r;
  r.near_field_bins = near_field_bins;
  r.first = EchoReturn{first_bin, first_bin, first_bin + 0.5, first_bin, peak};
  return r;
}

// A ping of 300 bins of 0.1 m from kHead along +x, in a horizontal scan plane, read as `r`.
PlacedRay ray_with(const PingReading& r, Vec3 origin = kHead, Vec3 direction = {1, 0, 0},
                   Vec3 normal = {0, 0, 1}) {
  PlacedRay ray;
  ray.origin = origin;
  ray.direction = direction;
  ray.plane_normal = normal;
  ray.bin_length_m = 0.1;
  ray.intensities.assign(300, 20);
  ray.reading = r;
  return ray;
}

// The parameters the figures worked out above use (the shipped defaults are tuned on the
// simulated surveys, docs/accuracy.md).
FanParams worked_figures() {
  FanParams p;
  p.detection.min_threshold = 60.0;
  p.first_before_second_weight = 0.6;
  return p;
}

FanParams no_prior() {
  FanParams p = worked_figures();
  p.first_observation_p = 0.5;  // the updates recorded are the model's own
  return p;
}

int max_arc_delta(const FanModel& m) {
  int best = 0;
  for (const auto& c : m.last_arc()) best = std::max(best, c.delta);
  return best;
}

TEST(FanModel, AWallTenMetresAheadIsWaterBeforeItWallAtItAndNothingBehind) {
  FanModel model(no_prior(), {}, kRes);
  TestMap map;
  FanPingStats st;
  // The wall's leading edge at bin 100 (10.0 m), its centre of power 10.05 m: free space
  // from the near field (0.8 m) to one bin before it (9.9 m), the arc over 9.95 .. 10.05 m
  // (arc_offset_m −0.05 from the centre of power, ± arc_half_depth_m 0.05).
  const std::uint64_t n = model.integrate_into(ray_with(reading_with_return(100, 150)), map, &st);
  ASSERT_GT(n, 0u);
  EXPECT_EQ(n, map.updates.size());
  EXPECT_TRUE(st.used);
  EXPECT_TRUE(st.has_return);

  std::set<CellKey, std::less<>> seen;
  std::uint32_t free_cells = 0, occupied_cells = 0;
  const auto axis = [](int x) { return CellKey{x, 0, -51}; };
  for (const auto& [k, d] : map.updates) {
    EXPECT_TRUE(seen.insert(k).second) << "cell updated twice in one ping";
    ASSERT_NE(d, 0);
    const Vec3 c = centre(k) - kHead;
    const double range = norm(c);
    // Nothing behind the arc (10.05 m, plus half a cell diagonal), nor in the near field.
    EXPECT_LE(range, 10.05 + 0.087);
    EXPECT_GE(range, 0.8 - 0.087);
    if (d < 0) {
      ++free_cells;
      // Free space: at most free_p's update, before 9.9 m, within ±1.5° of the scan plane
      // and ±1.5° in plane (plus half a cell).
      EXPECT_GE(d, -13);
      EXPECT_LE(range, 9.9 + 0.087);
      EXPECT_LE(std::abs(c.z), range * std::tan(1.5 * kDeg) + 0.051) << k.x << " " << k.z;
      EXPECT_LE(std::abs(c.y), range * std::tan(1.5 * kDeg) + 0.051) << k.x << " " << k.y;
    } else {
      ++occupied_cells;
      // The arc: 9.95 .. 10.05 m, over ±10° out of plane and ±0.9° in plane.
      EXPECT_GE(range, 9.95 - 0.087);
      EXPECT_LE(std::abs(c.z), 10.05 * std::sin(10.0 * kDeg) + 0.051) << k.z;
      EXPECT_LE(std::abs(c.y), 10.05 * std::sin(0.9 * kDeg) + 0.051) << k.y;
    }
  }
  EXPECT_EQ(st.free_cells, free_cells);
  EXPECT_EQ(st.occupied_cells, occupied_cells);
  // On the axis: near field to 0.8 m, water from 1 m to 9.8 m, the free margin, then the wall.
  // From 2.5 m on the rays nearest the axis are within 0.25° of it, where the pattern is within
  // a sixteenth or two of 1. Nearer, every 4th and 8th direction is traced and the level is the
  // tracing ray's (0.75° off the axis: 0.71 of it, −9 steps), not the cell's own.
  for (int x = 0; x <= 6; ++x) EXPECT_EQ(map.get(axis(x)), kUnknownCell) << x;
  for (int x = 10; x <= 97; ++x) {
    EXPECT_LE(static_cast<int>(map.get(axis(x))), 128 - (x >= 25 ? 11 : 9)) << x;
  }
  EXPECT_GE(map.get(axis(99)), kUnknownCell) << "the free margin is not carved";
  EXPECT_GT(map.get(axis(100)), kUnknownCell);
  for (int x = 102; x < 300; ++x) EXPECT_EQ(map.get(axis(x)), kUnknownCell) << x;
  // Out of the free band (5° up at 8 m) no water; on the arc at 5° up, a share of the wall.
  EXPECT_EQ(map.get({80, 0, -44}), kUnknownCell);
  EXPECT_EQ(max_arc_delta(model), 65) << "the likeliest cell gets the full update";
  int at_five_degrees = 0;
  for (const auto& c : model.last_arc()) {
    if (c.key.z == -42 && c.key.y == 0) at_five_degrees = std::max(at_five_degrees, c.delta);
  }
  EXPECT_GT(at_five_degrees, 0);
  EXPECT_LT(at_five_degrees, 65);
  // 15° out of plane is outside the modelled fan.
  for (const auto& [k, d] : map.updates) EXPECT_LT(k.z, -51 + 20) << "z " << k.z;
}

TEST(FanModel, AStrongerReturnIsLikelierAWall) {
  const auto largest = [](std::uint8_t peak) {
    FanModel model(no_prior(), {}, kRes);
    TestMap map;
    model.integrate_into(ray_with(reading_with_return(100, peak)), map);
    return max_arc_delta(model);
  };
  EXPECT_EQ(largest(60), 6);
  EXPECT_EQ(largest(150), 65);
  EXPECT_EQ(largest(160), 78);
  EXPECT_EQ(largest(230), 78);
}

TEST(FanModel, ASecondReturnMarksItsOwnArcWithLessWeightAndCarvesNothingBetween) {
  PingReading r = reading_with_return(100, 150);
  r.second = EchoReturn{150, 150, 150.5, 150, 150};  // 15.0 m, centre of power 15.05 m
  FanModel model(no_prior(), {}, kRes);
  TestMap map;
  model.integrate_into(ray_with(r), map);
  int first_arc = 0, second_arc = 0;
  for (const auto& c : model.last_arc()) {
    const double range = norm(centre(c.key) - kHead);
    ASSERT_TRUE(std::abs(range - 10.0) < 0.15 || std::abs(range - 15.0) < 0.15) << range;
    (range < 12.5 ? first_arc : second_arc) =
        std::max(range < 12.5 ? first_arc : second_arc, c.delta);
  }
  // Both odds' changes scaled by 0.6: the second return's (second_return_weight) and the first
  // one's before it (first_before_second_weight).
  EXPECT_EQ(first_arc, 51);
  EXPECT_EQ(second_arc, 51);
  FanParams as_any = no_prior();
  as_any.first_before_second_weight = 1.0;
  FanModel unscaled(as_any, {}, kRes);
  TestMap other;
  unscaled.integrate_into(ray_with(r), other);
  int unscaled_first = 0;
  for (const auto& c : unscaled.last_arc()) {
    if (norm(centre(c.key) - kHead) < 12.5) unscaled_first = std::max(unscaled_first, c.delta);
  }
  EXPECT_EQ(unscaled_first, 65);
  // Between the two returns and behind the second, nothing: the first may have been the wall.
  const auto axis = [](int x) { return CellKey{x, 0, -51}; };
  for (int x = 102; x <= 147; ++x) EXPECT_EQ(map.get(axis(x)), kUnknownCell) << x;
  for (int x = 152; x < 300; ++x) EXPECT_EQ(map.get(axis(x)), kUnknownCell) << x;
  EXPECT_GT(map.get(axis(150)), kUnknownCell);

  // With the weight 0 the second return is ignored.
  FanParams off = no_prior();
  off.second_return_weight = 0.0;
  FanModel ignoring(off, {}, kRes);
  TestMap plain;
  ignoring.integrate_into(ray_with(r), plain);
  for (const auto& c : ignoring.last_arc()) EXPECT_LT(norm(centre(c.key) - kHead), 10.2);
  EXPECT_EQ(plain.get(axis(150)), kUnknownCell);

  // A wall the map is sure of on the first arc hides the second behind it.
  FanModel blocked(no_prior(), {}, kRes);
  TestMap known;
  for (int z = -75; z <= -27; ++z) {  // the whole modelled fan at 10 m: ±10° is ±1.8 m
    for (int y = -5; y <= 5; ++y) known.set({100, y, z}, 250);
  }
  blocked.integrate_into(ray_with(r), known);
  for (const auto& c : blocked.last_arc()) {
    EXPECT_LT(norm(centre(c.key) - kHead), 10.2) << "behind a known wall";
  }
}

TEST(FanModel, WithoutAReturnThePingIsWaterOnlyToFreeWithoutReturnM) {
  PingReading r;
  r.near_field_bins = 8;
  {
    // The default: 3 m. A wall at grazing incidence may echo below the threshold: nothing
    // beyond 3 m is carved.
    FanModel model(no_prior(), {}, kRes);
    TestMap map;
    FanPingStats st;
    model.integrate_into(ray_with(r), map, &st);
    EXPECT_TRUE(st.used);
    EXPECT_FALSE(st.has_return);
    EXPECT_EQ(st.occupied_cells, 0u);
    EXPECT_LT(map.get({25, 0, -51}), kUnknownCell);
    EXPECT_EQ(map.get({35, 0, -51}), kUnknownCell);
    EXPECT_EQ(map.get({250, 0, -51}), kUnknownCell);
    ASSERT_FALSE(map.updates.empty());
    for (const auto& [k, d] : map.updates) {
      EXPECT_LT(d, 0);
      EXPECT_LE(norm(centre(k) - kHead), 3.0 + 0.087);
    }
  }
  {
    // Set to the whole ping, the ping is water to its end.
    FanParams p = no_prior();
    p.free_without_return_m = 1000.0;
    FanModel model(p, {}, kRes);
    TestMap map;
    FanPingStats st;
    model.integrate_into(ray_with(r), map, &st);
    EXPECT_TRUE(st.used);
    EXPECT_FALSE(st.has_return);
    EXPECT_EQ(st.occupied_cells, 0u);
    EXPECT_LT(map.get({250, 0, -51}), kUnknownCell);
    for (const auto& [k, d] : map.updates) {
      EXPECT_LT(d, 0);
      EXPECT_LE(norm(centre(k) - kHead), 30.0 + 0.087);
    }
  }
  {
    FanParams p = no_prior();
    p.free_without_return_m = 1000.0;
    p.max_range_m = 12.0;
    FanModel model(p, {}, kRes);
    TestMap map;
    model.integrate_into(ray_with(r), map);
    EXPECT_LT(map.get({110, 0, -51}), kUnknownCell);
    for (const auto& [k, d] : map.updates) EXPECT_LE(norm(centre(k) - kHead), 12.0 + 0.087);
    // A return beyond max_range_m is no return.
    FanPingStats st;
    model.integrate_into(ray_with(reading_with_return(200, 150)), map, &st);
    EXPECT_FALSE(st.has_return);
    EXPECT_EQ(st.occupied_cells, 0u);
  }
}

TEST(FanModel, NoEvidenceWhileTheDetectorLearnsOrIsBlocked) {
  FanModel model(no_prior(), {}, kRes);
  TestMap map;
  FanPingStats st;
  PingReading learning = reading_with_return(100, 150);
  learning.learning = true;
  EXPECT_EQ(model.integrate_into(ray_with(learning), map, &st), 0u);
  EXPECT_FALSE(st.used);
  PingReading blocked;
  blocked.near_field_bins = 20;
  blocked.blocked_in_near_field = true;
  EXPECT_EQ(model.integrate_into(ray_with(blocked), map, &st), 0u);
  EXPECT_FALSE(st.used);
  EXPECT_TRUE(map.cells.empty());
}

TEST(FanModel, ItsOwnDetectorLearns64PingsThenPlacesTheWall) {
  FanModel model(no_prior(), {}, kRes);
  TestMap map;
  for (int k = 0; k <= 64; ++k) {
    PlacedRay ray = ray_with({});
    ray.reading.reset();
    // The defaults' threshold once learnt: 50 + 2 · (50 − 40) = 70 counts.
    for (auto& v : ray.intensities) v = k % 4 == 0 ? 40 : 50;
    // A return is min_run_bins (3) in a row.
    if (k == 64) ray.intensities[100] = ray.intensities[101] = ray.intensities[102] = 150;
    FanPingStats st;
    const std::uint64_t n = model.integrate_into(ray, map, &st);
    if (k < 64) {
      ASSERT_EQ(n, 0u) << k;
      ASSERT_FALSE(st.used) << k;
      continue;
    }
    EXPECT_TRUE(st.used);
    EXPECT_TRUE(st.has_return);
  }
  EXPECT_EQ(model.detector().pings_learnt(), 65u);
  // Three equal bins 100 to 102: the centre of power at 10.15 m, the arc about 10.1 m, free
  // space to 9.9 m.
  EXPECT_LT(map.get({50, 0, -51}), kUnknownCell);
  EXPECT_GT(map.get({100, 0, -51}), kUnknownCell);
  EXPECT_EQ(map.get({105, 0, -51}), kUnknownCell);
}

// A wall the map is sure of (p 0.97) across the whole fan, 5 m ahead: cells x = 50, y and z
// ±2 m around the head.
void known_wall(TestMap& map, int x) {
  for (int y = -20; y <= 20; ++y)
    for (int z = -71; z <= -31; ++z) map.set({x, y, z}, 240);
}

TEST(FanModel, AKnownWallStopsTheBeamNeitherCarvedNorLookedThrough) {
  FanModel model(no_prior(), {}, kRes);
  TestMap map;
  known_wall(map, 50);
  const auto before = map.cells;
  FanPingStats st;
  model.integrate_into(ray_with(reading_with_return(100, 150)), map, &st);
  EXPECT_TRUE(st.used);
  EXPECT_EQ(st.occupied_cells, 0u) << "the return's arc lies behind the known wall";
  ASSERT_FALSE(map.updates.empty());
  for (const auto& [k, d] : map.updates) {
    EXPECT_LT(k.x, 50) << "behind the wall";
    EXPECT_FALSE(before.contains(k)) << "the wall itself is not carved";
  }
  EXPECT_LT(map.get({40, 0, -51}), kUnknownCell);
}

TEST(FanModel, AKnownWallInsideTheNearFieldStopsEverything) {
  FanModel model(no_prior(), {}, kRes);
  TestMap map;
  // At 0.5 .. 0.6 m, ±0.15 m: wider than the whole modelled fan there.
  for (int y = -1; y <= 1; ++y)
    for (int z = -52; z <= -50; ++z) map.set({5, y, z}, 240);
  FanPingStats st;
  EXPECT_EQ(model.integrate_into(ray_with(reading_with_return(100, 150)), map, &st), 0u);
  EXPECT_EQ(st.free_cells, 0u);
  EXPECT_EQ(st.occupied_cells, 0u);
}

// The arc cells at ±5° out of plane: z = −5.05 ± 0.9 m, x 9.8 .. 10.1 m, y across the beam.
std::vector<CellKey> arc_cells_at(int z) {
  std::vector<CellKey> out;
  for (int x = 98; x <= 100; ++x)
    for (int y = -1; y <= 1; ++y) out.push_back({x, y, z});
  return out;
}

int largest_delta_at(const FanModel& m, int z) {
  int best = 0;
  for (const auto& c : m.last_arc()) {
    if (c.key.z == z) best = std::max(best, c.delta);
  }
  return best;
}

TEST(FanModel, TheMapsBeliefSharesTheReturnAmongTheArcsCells) {
  // 5° above the plane cells other pings saw as likely wall (p 0.7), 5° below cells they saw
  // as likely water (p 0.3): the beam pattern is the same at both, the shares are not.
  FanModel model(no_prior(), {}, kRes);
  TestMap map;
  const LogOddsScale s;
  for (const CellKey k : arc_cells_at(-42)) map.set(k, s.value_for(0.7));
  for (const CellKey k : arc_cells_at(-60)) map.set(k, s.value_for(0.3));
  TestMap same = map;
  model.integrate_into(ray_with(reading_with_return(100, 150)), map);
  const int above = largest_delta_at(model, -42), below = largest_delta_at(model, -60);
  EXPECT_GT(below, 0);
  EXPECT_GT(above, below + 10);
  // Without the prior's weight (exponent 0) both sides get the same share.
  FanParams flat = no_prior();
  flat.prior_exponent = 0.0;
  FanModel model0(flat, {}, kRes);
  model0.integrate_into(ray_with(reading_with_return(100, 150)), same);
  EXPECT_EQ(largest_delta_at(model0, -42), largest_delta_at(model0, -60));
}

TEST(FanModel, DirectionsWhosePathEndsInKnownWaterGetTheLargerShare) {
  // Other pings carved the water 0.3 m before the arc 5° above the plane (support_depth_m):
  // that way the echo can have come. 5° below the path ends in cells no ping saw (under a floor,
  // in the rock): the same beam pattern, unsupported_share 0.4 of its weight. The arc cells
  // themselves are unknown on both sides.
  const auto shares = [](double unsupported_share) {
    FanParams p = no_prior();
    p.unsupported_share = unsupported_share;
    FanModel model(p, {}, kRes);
    TestMap map;
    const LogOddsScale s;
    // 9.65 m along 5° up and down: x 96, z −5.05 ± 0.84 m.
    for (int y = -1; y <= 1; ++y) {
      for (int x = 95; x <= 97; ++x) {
        for (int z = -44; z <= -42; ++z) map.set({x, y, z}, s.value_for(0.3));
      }
    }
    model.integrate_into(ray_with(reading_with_return(100, 150)), map);
    return std::pair{largest_delta_at(model, -43), largest_delta_at(model, -59)};
  };
  const auto [above, below] = shares(0.4);
  EXPECT_GT(below, 0);
  EXPECT_GT(above, below + 5);
  // Off (every direction alike), the pattern alone decides: the same on both sides.
  const auto [above1, below1] = shares(1.0);
  EXPECT_EQ(above1, below1);
  EXPECT_GT(below1, below);
}

TEST(FanModel, TheArcLiesHalfAPulseBeforeTheCentreOfPower) {
  // The centre of power at 10.08 m: the arc (arc_offset_m −0.05, ± 0.05) spans 9.98 .. 10.08 m,
  // cells x = 99 and 100 on the axis; with no offset 10.03 .. 10.13 m, cells 100 and 101.
  const auto axis_cells = [](std::optional<double> offset) {
    FanParams p = no_prior();
    if (offset) p.arc_offset_m = *offset;
    FanModel model(p, {}, kRes);
    TestMap map;
    PingReading r = reading_with_return(100, 150);
    r.first->centroid_bin = 100.8;
    model.integrate_into(ray_with(r), map);
    std::set<int> xs;
    for (const auto& c : model.last_arc()) {
      if (c.key.z == -51 && c.key.y == 0 && c.delta > 0) xs.insert(c.key.x);
    }
    return xs;
  };
  EXPECT_EQ(axis_cells(std::nullopt), (std::set<int>{99, 100}));
  EXPECT_EQ(axis_cells(0.0), (std::set<int>{100, 101}));
}

TEST(FanModel, AConfidentWallOnTheArcTakesTheFullUpdate) {
  FanModel model(no_prior(), {}, kRes);
  TestMap map;
  const CellKey wall{100, 0, -42};  // 5° up, on the arc
  map.set(wall, 200);               // p 0.90: confident
  model.integrate_into(ray_with(reading_with_return(100, 150)), map);
  int wall_delta = 0, axis_delta = 0;
  for (const auto& c : model.last_arc()) {
    if (c.key == wall) wall_delta = c.delta;
    if (c.key.z == -51) axis_delta = std::max(axis_delta, c.delta);
  }
  EXPECT_EQ(wall_delta, 65);
  EXPECT_GT(axis_delta, 0);
  EXPECT_LT(axis_delta, 65);
}

TEST(FanModel, ACellFirstObservedStartsFromFirstObservationP) {
  const CellKey water{50, 0, -51};
  const auto twice = [&](double first_p) {
    FanParams p = worked_figures();
    p.first_observation_p = first_p;
    FanModel model(p, {}, kRes);
    TestMap map;
    const PlacedRay ray = ray_with(reading_with_return(100, 150));
    model.integrate_into(ray, map);
    const int v1 = map.get(water);
    model.integrate_into(ray, map);
    const int v2 = map.get(water);
    // v1 = 128 + prior + d, v2 = v1 + d: the prior alone is (v1 − 128) − (v2 − v1).
    EXPECT_LT(v2, v1);
    return (v1 - 128) - (v2 - v1);
  };
  EXPECT_EQ(twice(0.30), -27);
  EXPECT_EQ(twice(0.50), 0);
  EXPECT_EQ(twice(0.70), 27);
}

TEST(FanModel, NothingAboveTheWaterSurfaceNorWithinItsMarginIsAWall) {
  // The head 1.05 m deep: the arc's upper part (up to 10° at 10 m, 1.7 m up) meets the
  // surface and is mirrored back down.
  const Vec3 shallow{0.0, 0.05, -1.05};
  const auto run = [&](double margin, bool mirror) {
    FanParams p = no_prior();
    p.surface_margin_m = margin;
    p.mirror_surface = mirror;
    FanModel model(p, {}, kRes);
    TestMap map;
    PlacedRay ray = ray_with(reading_with_return(100, 150), shallow);
    ray.water_surface_z = 0.0;
    model.integrate_into(ray, map);
    return map;
  };
  for (const bool mirror : {true, false}) {
    const TestMap map = run(0.2, mirror);
    int occupied = 0;
    for (const auto& [k, d] : map.updates) {
      EXPECT_LT(centre(k).z, 0.0) << "a cell in the air";
      if (d > 0) {
        ++occupied;
        EXPECT_LE(centre(k).z, -0.2);
      }
    }
    EXPECT_GT(occupied, 0);
  }
  const TestMap deep_margin = run(1.0, true);
  int between = 0;
  for (const auto& [k, d] : run(0.0, true).updates) {
    if (d > 0 && centre(k).z > -1.0) ++between;
  }
  EXPECT_GT(between, 0) << "without a margin the wall reaches up to the surface";
  for (const auto& [k, d] : deep_margin.updates) {
    if (d > 0) {
      EXPECT_LE(centre(k).z, -1.0);
    }
  }
}

TEST(FanModel, TheWaterSurfaceIsAMirror) {
  // The beam tilted 20° up from 1.05 m deep meets the surface 3.07 m out. A return at 10.05 m
  // of path is where the mirror image of the straight path puts it: (10.05 cos 20°, ·,
  // −(−1.05 + 10.05 sin 20°)) = (9.44, 0.05, −2.39).
  const Vec3 o{0.0, 0.05, -1.05};
  const double e = 20.0 * kDeg;
  const Vec3 d{std::cos(e), 0.0, std::sin(e)}, n{-std::sin(e), 0.0, std::cos(e)};
  struct Run {
    TestMap map;
    FanPingStats stats;
    std::vector<FanModel::ArcCell> arc;
  };
  const auto run = [&](bool mirror) {
    FanParams p = no_prior();
    p.mirror_surface = mirror;
    FanModel model(p, {}, kRes);
    PlacedRay ray = ray_with(reading_with_return(100, 150), o, d, n);
    ray.water_surface_z = 0.0;
    Run r;
    model.integrate_into(ray, r.map, &r.stats);
    r.arc = model.last_arc();
    return r;
  };
  const Run mirrored = run(true);
  const FanPingStats& st = mirrored.stats;
  EXPECT_TRUE(st.has_return);
  ASSERT_GT(st.occupied_cells, 0u);
  CellKey best{};
  int best_delta = 0;
  for (const auto& c : mirrored.arc) {
    if (c.delta > best_delta) {
      best_delta = c.delta;
      best = c.key;
    }
  }
  EXPECT_EQ(best_delta, 65);
  EXPECT_LT(norm(centre(best) - Vec3{9.44, 0.05, -2.39}), 0.3)
      << centre(best).x << " " << centre(best).z;
  for (const auto& [k, dl] : mirrored.map.updates) EXPECT_LT(centre(k).z, 0.0);
  // Free space is carved on the way down, too: 1.5 m past the turn, mirrored (4.57 m of path).
  const Vec3 down{4.57 * std::cos(e), 0.05, -(-1.05 + 4.57 * std::sin(e))};
  EXPECT_LT(mirrored.map.get(*cell_of(down, kRes)), kUnknownCell);

  // Without the mirror a path that meets the surface ends there: every direction of this fan
  // meets it within 1.05 / sin 10° = 6.05 m, so no wall at all and nothing farther out.
  const Run stopped = run(false);
  EXPECT_EQ(stopped.stats.occupied_cells, 0u);
  EXPECT_GT(stopped.stats.free_cells, 0u);
  for (const auto& [k, dl] : stopped.map.updates) EXPECT_LE(norm(centre(k) - o), 6.05 + 0.087);
}

TEST(FanModel, TwoMapsJudgeByThePriorAndWriteTheTarget) {
  // The refinement pass: the first pass's map (a known wall 5 m ahead) judges the ping, an
  // empty map receives it.
  FanModel model(worked_figures(), {}, kRes);  // first_observation_p 0.335
  TestMap prior, target;
  known_wall(prior, 50);
  const auto prior_before = prior.cells;
  model.integrate_into(ray_with(reading_with_return(100, 150)), prior, target);
  EXPECT_EQ(prior.cells, prior_before);
  EXPECT_TRUE(prior.updates.empty());
  ASSERT_FALSE(target.updates.empty());
  for (const auto& [k, d] : target.updates) {
    EXPECT_LT(k.x, 50);
    EXPECT_LT(d, 0);
  }
  // The target's cells were unknown: each started from first_observation_p (−22 steps) and
  // took at most free_p's −13.
  for (const auto& [k, v] : target.cells) {
    EXPECT_LE(v, 128 - 22 - 1);
    EXPECT_GE(v, 128 - 22 - 13);
  }
  // The facade does the same.
  BeamModelParams bp;
  SonarModel facade(bp, {}, kRes);
  TestMap target2;
  facade.integrate_into(ray_with(reading_with_return(100, 150)), prior, target2);
  EXPECT_EQ(target2.cells, target.cells);
}

// A flat vertical wall met at 60° incidence by the axis of the horizontal scan at 10 m: its normal
// points back at the head, turned 60° towards −y. At bearing β (about z, towards +y) the wall lies
// at 10 · cos 60° / cos(β − 60°): 10 m on the axis, farther at negative bearings. Its slope across
// the beam on the axis, dr/dθ = 10 · cos 60° · sin(−60°) / cos²(60°) = −17.3 m a radian.
constexpr double kIncidence = 60.0 * kDeg;
const Vec3 kWallNormal{-std::cos(kIncidence), -std::sin(kIncidence), 0.0};
const Vec3 kWallPoint = kHead + Vec3{10.0, 0.0, 0.0};
const double kWallSlope = 10.0 * std::cos(kIncidence) * std::sin(-kIncidence) /
                          (std::cos(kIncidence) * std::cos(kIncidence));
double off_wall(Vec3 p) {
  return std::abs(dot(p - kWallPoint, kWallNormal));
}
double wall_range(double bearing) {
  return 10.0 * std::cos(kIncidence) / std::cos(bearing - kIncidence);
}

// The ping on the axis, read with `slope`: its leading edge where the beam's near side (+1.5°)
// meets the wall, its centre of power at 10 m (the arc offset is 0 below).
PlacedRay oblique_ping(double slope) {
  PingReading r;
  r.near_field_bins = 8;
  const int lead = static_cast<int>(wall_range(1.5 * kDeg) / 0.1);
  r.first = EchoReturn{lead, lead, 100.0, 100, 150};
  r.wall_slope = slope;
  return ray_with(r);
}

FanParams oblique_params() {
  FanParams p = no_prior();
  p.arc_offset_m = 0.0;
  p.occupied_in_plane_half_deg = 1.5;  // the whole beam, so that the arc's sweep across it shows
  return p;
}

// The farthest of the arc's cells in the scan plane from the wall.
double arc_off_wall(const FanModel& model) {
  double farthest = 0.0;
  for (const auto& c : model.last_arc()) {
    if (c.key.z == -51 && c.delta > 0) farthest = std::max(farthest, off_wall(centre(c.key)));
  }
  return farthest;
}

TEST(FanModel, TheArcFollowsTheSlopeOfAWallMetObliquely) {
  FanModel model(oblique_params(), {}, kRes);
  TestMap map;
  model.integrate_into(oblique_ping(kWallSlope), map);
  EXPECT_EQ(model.last_wall_slope(), kWallSlope);
  // The arc lies on the wall: within a cell's half diagonal (0.071 m) and the arc's half depth
  // (0.05 m, times cos 60° across the wall) of it, all across the beam, to within the line's
  // curvature (2 mm at ±1.5°).
  EXPECT_LE(arc_off_wall(model), 0.071 + 0.025 + 0.01);
  // Without the slope the arc is a sphere at 10 m, 10 · sin 1.5° · sin 60° = 0.23 m off the wall
  // at the beam's edges.
  FanModel spherical(oblique_params(), {}, kRes);
  TestMap other;
  spherical.integrate_into(oblique_ping(0.0), other);
  EXPECT_EQ(spherical.last_wall_slope(), 0.0);
  EXPECT_GT(arc_off_wall(spherical), 0.18);
}

TEST(FanModel, FreeSpaceReachesTheSlopingWallOnTheBeamsFarSide) {
  // 1.2° to the far side (−y) the wall lies at 10.38 m, 0.9 m beyond the leading edge (9.5 m);
  // the cell 9.8 m along that direction (before the axis's arc at 9.95 m) is water when the
  // slope is known, untouched without: free space then ends a bin before the leading edge.
  const auto at_far_side = [](double slope, bool free_along_slope) {
    FanParams p = oblique_params();
    p.free_along_slope = free_along_slope;
    FanModel model(p, {}, kRes);
    TestMap map;
    model.integrate_into(oblique_ping(slope), map);
    const double a = -1.2 * kDeg;
    const Vec3 q = kHead + Vec3{std::cos(a), std::sin(a), 0.0} * 9.8;
    return map.get({static_cast<int>(std::floor(q.x / kRes)),
                    static_cast<int>(std::floor(q.y / kRes)),
                    static_cast<int>(std::floor(q.z / kRes))});
  };
  ASSERT_GT(wall_range(-1.2 * kDeg), 10.3);
  EXPECT_LT(at_far_side(kWallSlope, true), kUnknownCell);
  EXPECT_EQ(at_far_side(kWallSlope, false), kUnknownCell);
  EXPECT_EQ(at_far_side(0.0, true), kUnknownCell);
}

TEST(FanModel, ASlopeSteeperThanTheLargestIncidenceOrNotFiniteIsNotFollowed) {
  // A logged ray's slope is checked as the reader checks it: at 10 m a wall at 75° slopes by
  // 37.3 m a radian at most.
  for (const double slope : {40.0, -40.0, std::numeric_limits<double>::infinity(),
                             std::numeric_limits<double>::quiet_NaN()}) {
    FanModel model(oblique_params(), {}, kRes);
    TestMap map;
    model.integrate_into(oblique_ping(slope), map);
    EXPECT_EQ(model.last_wall_slope(), 0.0) << slope;
  }
  FanParams off = oblique_params();
  off.slope_max_incidence_deg = 0.0;
  FanModel model(off, {}, kRes);
  TestMap map;
  model.integrate_into(oblique_ping(kWallSlope), map);
  EXPECT_EQ(model.last_wall_slope(), 0.0) << "switched off";
}

TEST(FanModel, TheSameRaysGiveTheSameUpdates) {
  FanModel a({}, {}, kRes), b({}, {}, kRes);
  TestMap ma, mb;
  for (int i = 0; i < 6; ++i) {
    const double t = (i * 7.0 - 20.0) * kDeg;
    const PlacedRay ray =
        ray_with(reading_with_return(80 + 5 * i, 120), kHead, {std::cos(t), std::sin(t), 0.0});
    a.integrate_into(ray, ma);
    b.integrate_into(ray, mb);
  }
  EXPECT_EQ(ma.updates, mb.updates);
}

TEST(FanModel, UnusableRaysAreIgnored) {
  FanModel model(no_prior(), {}, kRes);
  TestMap map;
  const double nan = std::numeric_limits<double>::quiet_NaN();
  std::vector<PlacedRay> bad(6, ray_with(reading_with_return(100, 150)));
  bad[0].intensities.clear();
  bad[1].bin_length_m = 0.0;
  bad[2].origin.x = nan;
  bad[3].plane_normal = {1, 0, 0};  // along the beam: no plane
  bad[4].bin_length_m = 10.0;       // 3 km of ping
  bad[5].direction.y = std::numeric_limits<double>::infinity();
  for (const PlacedRay& r : bad) {
    FanPingStats st;
    EXPECT_EQ(model.integrate_into(r, map, &st), 0u);
    EXPECT_FALSE(st.used);
  }
  EXPECT_TRUE(map.cells.empty());
}

TEST(FanModel, ValidateNamesEachBadParameter) {
  EXPECT_EQ(validate(FanParams{}), "");
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();
  struct Case {
    std::function<void(FanParams&)> set;
    const char* names;
  };
  const std::vector<Case> cases = {
      {[](auto& p) { p.in_plane_width_deg = 0.0; }, "in-plane width"},
      {[](auto& p) { p.in_plane_width_deg = 90.0; }, "in-plane width"},
      {[&](auto& p) { p.in_plane_width_deg = nan; }, "in-plane width"},
      {[](auto& p) { p.out_of_plane_width_deg = 0.0; }, "out-of-plane width"},
      {[](auto& p) { p.out_of_plane_width_deg = 120.0; }, "out-of-plane width"},
      {[](auto& p) { p.free_p = 0.0; }, "free_p"},
      {[](auto& p) { p.free_p = 0.51; }, "free_p"},
      {[](auto& p) { p.return_p = 0.49; }, "return_p"},
      {[](auto& p) { p.return_p = 1.0; }, "return_p"},
      {[](auto& p) { p.free_half_width_deg = -0.1; }, "free_half_width_deg"},
      {[](auto& p) { p.free_half_width_deg = 10.5; }, "free_half_width_deg"},  // > 20 / 2
      {[](auto& p) { p.occupied_in_plane_half_deg = 0.0; }, "occupied_in_plane_half_deg"},
      {[](auto& p) { p.occupied_in_plane_half_deg = 1.6; }, "occupied_in_plane_half_deg"},
      {[](auto& p) { p.strong_return_p = 0.54; }, "strong_return_p"},  // below return_p
      {[](auto& p) { p.strong_return_p = 1.0; }, "strong_return_p"},
      {[](auto& p) { p.strong_return_counts = 0.5; }, "strong_return_counts"},
      {[](auto& p) { p.strong_return_counts = 256.0; }, "strong_return_counts"},
      {[](auto& p) { p.first_observation_p = 0.0; }, "first_observation_p"},
      {[](auto& p) { p.first_observation_p = 1.0; }, "first_observation_p"},
      {[](auto& p) { p.surface_margin_m = -0.1; }, "surface_margin_m"},
      {[](auto& p) { p.surface_margin_m = 10.5; }, "surface_margin_m"},
      {[](auto& p) { p.confident_p = 0.5; }, "confident_p"},
      {[](auto& p) { p.confident_p = 1.01; }, "confident_p"},
      {[](auto& p) { p.prior_exponent = -1.0; }, "prior_exponent"},
      {[](auto& p) { p.prior_exponent = 16.5; }, "prior_exponent"},
      {[](auto& p) { p.arc_half_depth_m = -0.01; }, "arc_half_depth_m"},
      {[](auto& p) { p.arc_half_depth_m = 5.5; }, "arc_half_depth_m"},
      {[](auto& p) { p.arc_offset_m = 1.5; }, "arc_offset_m"},
      {[](auto& p) { p.unsupported_share = -0.1; }, "unsupported_share"},
      {[](auto& p) { p.support_depth_m = 6.0; }, "support_depth_m"},
      {[](auto& p) { p.free_margin_bins = -1; }, "free_margin_bins"},
      {[](auto& p) { p.free_margin_bins = 17; }, "free_margin_bins"},
      {[](auto& p) { p.free_without_return_m = -1.0; }, "free_without_return_m"},
      {[&](auto& p) { p.free_without_return_m = inf; }, "free_without_return_m"},
      {[](auto& p) { p.max_range_m = -1.0; }, "max range"},
      {[&](auto& p) { p.max_range_m = inf; }, "max range"},
      {[](auto& p) { p.second_return_weight = -0.1; }, "second_return_weight"},
      {[](auto& p) { p.second_return_weight = 1.1; }, "second_return_weight"},
      {[](auto& p) { p.first_before_second_weight = -0.1; }, "first_before_second_weight"},
      {[](auto& p) { p.first_before_second_weight = 1.1; }, "first_before_second_weight"},
      {[](auto& p) { p.slope_max_incidence_deg = -1.0; }, "slope_max_incidence_deg"},
      {[](auto& p) { p.slope_max_incidence_deg = 90.0; }, "slope_max_incidence_deg"},
      {[&](auto& p) { p.slope_max_gap_s = nan; }, "slope_max_gap_s"},
      {[](auto& p) { p.slope_max_gap_s = 61.0; }, "slope_max_gap_s"},
      {[](auto& p) { p.detection.min_run_bins = 0; }, "min_run_bins"},
  };
  for (const Case& c : cases) {
    FanParams p;
    c.set(p);
    const std::string why = validate(p);
    EXPECT_NE(why.find(c.names), std::string::npos) << c.names << ": \"" << why << "\"";
    EXPECT_THROW(FanModel(p, {}, kRes), std::invalid_argument) << c.names;
  }
  for (const double r : {0.0, -0.1, nan, inf}) {
    EXPECT_THROW(FanModel({}, {}, r), std::invalid_argument) << r;
  }
}

using nlohmann::json;

FanParams parse(const json& j) {
  protocol::ConfigNode node(j, "map.beam.fan");
  return parse_fan_params(node);
}

std::string parse_error(const json& j) {
  try {
    (void)parse(j);
  } catch (const protocol::ConfigError& e) {
    return e.what();
  }
  return "";
}

TEST(FanConfig, EveryKeyIsReadAndMissingOnesKeepTheDefaults) {
  EXPECT_EQ(parse(json::object()), FanParams{});
  const json j = {{"in_plane_width_deg", 4.0},
                  {"out_of_plane_width_deg", 30.0},
                  {"free_half_width_deg", 2.5},
                  {"occupied_in_plane_half_deg", 1.2},
                  {"free_p", 0.35},
                  {"return_p", 0.6},
                  {"strong_return_p", 0.9},
                  {"strong_return_counts", 170.0},
                  {"first_observation_p", 0.25},
                  {"confident_p", 0.85},
                  {"prior_exponent", 1.5},
                  {"arc_half_depth_m", 0.08},
                  {"arc_offset_m", -0.02},
                  {"unsupported_share", 0.6},
                  {"support_depth_m", 0.5},
                  {"free_margin_bins", 2},
                  {"free_without_return_m", 5.0},
                  {"max_range_m", 40.0},
                  {"surface_margin_m", 0.3},
                  {"mirror_surface", false},
                  {"second_return_weight", 0.25},
                  {"first_before_second_weight", 0.8},
                  {"slope_max_incidence_deg", 60.0},
                  {"slope_max_gap_s", 0.5},
                  {"free_along_slope", false},
                  {"detection",
                   {{"adaptive", false},
                    {"min_threshold", 50.0},
                    {"sigma_factor", 3.0},
                    {"min_spread", 5.0},
                    {"ring_down_counts", 150.0},
                    {"min_range_m", 1.0},
                    {"min_run_bins", 3},
                    {"warmup_pings", 32},
                    {"memory_pings", 256},
                    {"max_returns", 1},
                    {"min_gap_bins", 4}}}};
  const FanParams f = parse(j);
  EXPECT_EQ(f.in_plane_width_deg, 4.0);
  EXPECT_EQ(f.out_of_plane_width_deg, 30.0);
  EXPECT_EQ(f.free_half_width_deg, 2.5);
  EXPECT_EQ(f.occupied_in_plane_half_deg, 1.2);
  EXPECT_EQ(f.free_p, 0.35);
  EXPECT_EQ(f.return_p, 0.6);
  EXPECT_EQ(f.strong_return_p, 0.9);
  EXPECT_EQ(f.strong_return_counts, 170.0);
  EXPECT_EQ(f.first_observation_p, 0.25);
  EXPECT_EQ(f.confident_p, 0.85);
  EXPECT_EQ(f.prior_exponent, 1.5);
  EXPECT_EQ(f.free_without_return_m, 5.0);
  EXPECT_EQ(f.arc_half_depth_m, 0.08);
  EXPECT_EQ(f.arc_offset_m, -0.02);
  EXPECT_EQ(f.unsupported_share, 0.6);
  EXPECT_EQ(f.support_depth_m, 0.5);
  EXPECT_EQ(f.free_margin_bins, 2);
  EXPECT_EQ(f.max_range_m, 40.0);
  EXPECT_EQ(f.surface_margin_m, 0.3);
  EXPECT_FALSE(f.mirror_surface);
  EXPECT_EQ(f.second_return_weight, 0.25);
  EXPECT_EQ(f.first_before_second_weight, 0.8);
  EXPECT_EQ(f.slope_max_incidence_deg, 60.0);
  EXPECT_EQ(f.slope_max_gap_s, 0.5);
  EXPECT_FALSE(f.free_along_slope);
  const EchoDetectorParams& d = f.detection;
  EXPECT_EQ(d.max_returns, 1);
  EXPECT_EQ(d.min_gap_bins, 4);
  EXPECT_FALSE(d.adaptive);
  EXPECT_EQ(d.min_threshold, 50.0);
  EXPECT_EQ(d.sigma_factor, 3.0);
  EXPECT_EQ(d.min_spread, 5.0);
  EXPECT_EQ(d.ring_down_counts, 150.0);
  EXPECT_EQ(d.min_range_m, 1.0);
  EXPECT_EQ(d.min_run_bins, 3);
  EXPECT_EQ(d.warmup_pings, 32);
  EXPECT_EQ(d.memory_pings, 256);
}

TEST(FanConfig, ABadValueIsRefusedNamingItsKey) {
  const std::vector<std::pair<json, std::string>> cases = {
      {{{"in_plane_width_deg", 0.0}}, "map.beam.fan.in_plane_width_deg"},
      {{{"out_of_plane_width_deg", 150.0}}, "map.beam.fan.out_of_plane_width_deg"},
      {{{"free_half_width_deg", -1.0}}, "map.beam.fan.free_half_width_deg"},
      {{{"occupied_in_plane_half_deg", 0.0}}, "map.beam.fan.occupied_in_plane_half_deg"},
      {{{"free_p", 0.6}}, "map.beam.fan.free_p"},
      {{{"return_p", 2}}, "map.beam.fan.return_p"},
      {{{"strong_return_p", 1.0}}, "map.beam.fan.strong_return_p"},
      {{{"strong_return_counts", 300.0}}, "map.beam.fan.strong_return_counts"},
      {{{"first_observation_p", 0.0}}, "map.beam.fan.first_observation_p"},
      {{{"confident_p", 0.5}}, "map.beam.fan.confident_p"},
      {{{"prior_exponent", 17.0}}, "map.beam.fan.prior_exponent"},
      {{{"arc_half_depth_m", 6.0}}, "map.beam.fan.arc_half_depth_m"},
      {{{"arc_offset_m", -1.5}}, "map.beam.fan.arc_offset_m"},
      {{{"unsupported_share", 1.5}}, "map.beam.fan.unsupported_share"},
      {{{"support_depth_m", -0.1}}, "map.beam.fan.support_depth_m"},
      {{{"free_margin_bins", 17}}, "map.beam.fan.free_margin_bins"},
      {{{"free_margin_bins", 1.5}}, "map.beam.fan.free_margin_bins"},
      {{{"free_without_return_m", -1.0}}, "map.beam.fan.free_without_return_m"},
      {{{"max_range_m", -1.0}}, "map.beam.fan.max_range_m"},
      {{{"surface_margin_m", 11.0}}, "map.beam.fan.surface_margin_m"},
      {{{"mirror_surface", "yes"}}, "map.beam.fan.mirror_surface"},
      {{{"retrun_p", 0.6}}, "map.beam.fan.retrun_p"},
      {{{"detection", {{"adaptive", 1}}}}, "map.beam.fan.detection.adaptive"},
      {{{"detection", {{"min_threshold", 0.5}}}}, "map.beam.fan.detection.min_threshold"},
      {{{"detection", {{"sigma_factor", 21.0}}}}, "map.beam.fan.detection.sigma_factor"},
      {{{"detection", {{"min_spread", -1.0}}}}, "map.beam.fan.detection.min_spread"},
      {{{"detection", {{"ring_down_counts", 257.0}}}}, "map.beam.fan.detection.ring_down_counts"},
      {{{"detection", {{"min_range_m", -0.5}}}}, "map.beam.fan.detection.min_range_m"},
      {{{"detection", {{"min_run_bins", 0}}}}, "map.beam.fan.detection.min_run_bins"},
      {{{"detection", {{"warmup_pings", 0}}}}, "map.beam.fan.detection.warmup_pings"},
      {{{"detection", {{"memory_pings", 0}}}}, "map.beam.fan.detection.memory_pings"},
      {{{"detection", {{"warm_up", 64}}}}, "map.beam.fan.detection.warm_up"},
      {{{"detection", 3}}, "map.beam.fan.detection"},
      // Keys that are each in range but not together: the error names the key at fault.
      {{{"free_half_width_deg", 12.0}}, "map.beam.fan.free_half_width_deg"},       // > 20 / 2
      {{{"in_plane_width_deg", 1.0}}, "map.beam.fan.occupied_in_plane_half_deg"},  // 0.9 > 0.5
      {{{"return_p", 0.95}}, "map.beam.fan.strong_return_p"},                      // 0.92 < 0.95
      {{{"detection", {{"min_threshold", 200.0}}}},
       "map.beam.fan.detection.ring_down_counts"},  // 160 < 200
      {{{"detection", {{"warmup_pings", 600}}}}, "map.beam.fan.detection.memory_pings"},
  };
  for (const auto& [j, key] : cases) {
    const std::string why = parse_error(j);
    EXPECT_EQ(why.rfind(key + ":", 0), 0u) << j.dump() << " -> \"" << why << "\"";
  }
}

}  // namespace
}  // namespace cavemap::mapping
