// The beam model: the DDA, the laser and slice geometries against hand-computed cells, the near
// field, the first strong return, the out-of-plane spread, and determinism.
#include <cmath>
#include <map>
#include <random>
#include <set>
#include <tuple>
#include <vector>

#include <gtest/gtest.h>

#include "cavemap/mapping/beam_model.hpp"
#include "cavemap/mapping/map_file.hpp"
#include "cavemap/mapping/octree_map.hpp"
#include "cavemap/mapping/segment_cells.hpp"

namespace cavemap::mapping {
namespace {

using Key = std::tuple<int, int, int>;
Key key(CellKey k) {
  return {k.x, k.y, k.z};
}

std::vector<std::pair<Key, int>> updates_of(const BeamModel& model, const PlacedRay& ray) {
  std::vector<std::pair<Key, int>> out;
  model.integrate(ray, [&](CellKey k, int d) { out.emplace_back(key(k), d); });
  return out;
}

PlacedRay ray_along_y(std::vector<std::uint8_t> intensities, double bin_length) {
  PlacedRay r;
  r.origin = {0.0, 0.0, 0.05};
  r.direction = {0, 1, 0};
  r.plane_normal = {0, 0, 1};
  r.bin_length_m = bin_length;
  r.intensities = std::move(intensities);
  return r;
}

TEST(MapSegment, AxisAlignedAndDiagonal) {
  std::vector<Key> cells;
  auto n = for_each_cell_on_segment({0.05, 0.05, 0.05}, {0.95, 0.05, 0.05}, 0.1,
                                    [&](CellKey k) { cells.push_back(key(k)); });
  ASSERT_EQ(n, 10u);
  for (int i = 0; i < 10; ++i) EXPECT_EQ(cells[static_cast<std::size_t>(i)], (Key{i, 0, 0}));
  cells.clear();
  // A single cell.
  n = for_each_cell_on_segment({0.01, 0.02, 0.03}, {0.09, 0.08, 0.07}, 0.1,
                               [&](CellKey k) { cells.push_back(key(k)); });
  EXPECT_EQ(n, 1u);
  // Backwards, across the origin, negative cells.
  cells.clear();
  n = for_each_cell_on_segment({0.25, -0.05, 0.05}, {-0.25, -0.05, 0.05}, 0.1,
                               [&](CellKey k) { cells.push_back(key(k)); });
  ASSERT_EQ(n, 6u);
  EXPECT_EQ(cells.front(), (Key{2, -1, 0}));
  EXPECT_EQ(cells.back(), (Key{-3, -1, 0}));
}

TEST(MapSegment, VisitsExactlyTheCellsCrossedFaceConnected) {
  std::mt19937 rng(42);
  std::uniform_real_distribution<double> u(-3.0, 3.0);
  for (int trial = 0; trial < 300; ++trial) {
    const Vec3 a{u(rng), u(rng), u(rng) * 0.3};
    const Vec3 b{u(rng), u(rng), u(rng) * 0.3};
    std::vector<CellKey> cells;
    for_each_cell_on_segment(a, b, 0.1, [&](CellKey k) { cells.push_back(k); });
    const CellKey ka = *cell_of(a, 0.1), kb = *cell_of(b, 0.1);
    ASSERT_EQ(cells.front(), ka);
    ASSERT_EQ(cells.back(), kb);
    ASSERT_EQ(cells.size(), static_cast<std::size_t>(std::abs(kb.x - ka.x) + std::abs(kb.y - ka.y) +
                                                     std::abs(kb.z - ka.z) + 1));
    std::set<Key> visited;
    for (std::size_t i = 0; i < cells.size(); ++i) {
      ASSERT_TRUE(visited.insert(key(cells[i])).second) << "cell visited twice";
      if (i > 0) {
        const int step = std::abs(cells[i].x - cells[i - 1].x) +
                         std::abs(cells[i].y - cells[i - 1].y) +
                         std::abs(cells[i].z - cells[i - 1].z);
        ASSERT_EQ(step, 1) << "not face-connected";
      }
    }
    // Every point of the segment lies in a visited cell (sampled finely, away from exact
    // boundaries where either neighbour is a valid choice).
    for (int s = 0; s <= 2000; ++s) {
      const double t = s / 2000.0;
      const Vec3 p = a + (b - a) * t;
      const CellKey k = *cell_of(p, 0.1);
      const double fx = p.x / 0.1 - std::floor(p.x / 0.1);
      const double fy = p.y / 0.1 - std::floor(p.y / 0.1);
      const double fz = p.z / 0.1 - std::floor(p.z / 0.1);
      const auto near_edge = [](double f) { return f < 1e-6 || f > 1 - 1e-6; };
      if (near_edge(fx) || near_edge(fy) || near_edge(fz)) continue;
      ASSERT_TRUE(visited.contains(key(k))) << "trial " << trial << " t " << t;
    }
  }
}

TEST(MapBeam, InverseModelInterpolatesAndBecomesDeltas) {
  BeamModelParams p;
  p.inverse_model = {{0, 0.4}, {90, 0.4}, {100, 0.6}, {255, 0.9}};
  const BeamModel m(p, LogOddsScale{}, 0.1);
  EXPECT_DOUBLE_EQ(m.probability(0), 0.4);
  EXPECT_DOUBLE_EQ(m.probability(90), 0.4);
  EXPECT_NEAR(m.probability(95), 0.5, 1e-12);
  EXPECT_DOUBLE_EQ(m.probability(255), 0.9);
  EXPECT_EQ(m.delta(95), 0);
  EXPECT_EQ(m.delta(0), -13);                                              // logit 0.4 · 32
  EXPECT_EQ(m.delta(255), static_cast<int>(std::round(logit(0.9) * 32)));  // 70
}

TEST(MapBeam, LaserUpdatesOneCellPerBinAtTheBinCentre) {
  BeamModelParams p;
  p.shape = BeamShape::laser;
  p.min_range_m = 0.0;
  p.after_first_hit = AfterFirstHit::all;
  const BeamModel m(p, LogOddsScale{}, 0.1);
  const auto u = updates_of(m, ray_along_y(std::vector<std::uint8_t>(10, 200), 0.1));
  ASSERT_EQ(u.size(), 10u);
  for (int i = 0; i < 10; ++i) {
    EXPECT_EQ(u[static_cast<std::size_t>(i)].first, (Key{0, i, 0}));  // centre (i + ½)·0.1
    EXPECT_EQ(u[static_cast<std::size_t>(i)].second, m.delta(200));
  }
}

TEST(MapBeam, NearFieldBinsAreIgnored) {
  BeamModelParams p;
  p.shape = BeamShape::laser;
  p.min_range_m = 0.3;  // bin centres 0.05, 0.15, 0.25 are nearer
  p.after_first_hit = AfterFirstHit::all;
  const BeamModel m(p, LogOddsScale{}, 0.1);
  const auto u = updates_of(m, ray_along_y(std::vector<std::uint8_t>(10, 200), 0.1));
  ASSERT_EQ(u.size(), 7u);
  EXPECT_EQ(u.front().first, (Key{0, 3, 0}));
}

TEST(MapBeam, SliceUpdatesEveryCellAcrossTheChordAtTheBinRange) {
  // A 60° beam along +y from (0, 0, 0.05), 1 m bins. Bin 2 is at r = 2.5 m: the chord runs
  // from 2.5·(−sin 30°, cos 30°) to 2.5·(sin 30°, cos 30°), i.e. x from −1.25 to 1.25 at
  // y = 2.165: cells x = −13..12, y = 21, z = 0 (by hand).
  BeamModelParams p;
  p.in_plane_width_deg = 60.0;
  p.min_range_m = 0.0;
  p.after_first_hit = AfterFirstHit::all;
  const BeamModel m(p, LogOddsScale{}, 0.1);
  const auto u = updates_of(m, ray_along_y({0, 0, 200}, 1.0));
  std::set<Key> bin2;
  for (const auto& [k, d] : u) {
    if (d == m.delta(200)) bin2.insert(k);
  }
  std::set<Key> want;
  for (int x = -13; x <= 12; ++x) want.insert({x, 21, 0});
  EXPECT_EQ(bin2, want);
  // Bin 0 (r = 0.5): x from −0.25 to 0.25 at y = 0.433: cells −3..2, y 4.
  std::set<Key> bin0;
  for (const auto& [k, d] : updates_of(m, ray_along_y({0}, 1.0))) bin0.insert(k);
  std::set<Key> want0;
  for (int x = -3; x <= 2; ++x) want0.insert({x, 4, 0});
  EXPECT_EQ(bin0, want0);
}

TEST(MapBeam, SliceInAVerticalPlane) {
  // Straight up from a vertical head scanning the plane across a north-facing ROV (normal along
  // +y): the chord at r runs along x.
  BeamModelParams p;
  p.in_plane_width_deg = 60.0;
  p.min_range_m = 0.0;
  p.after_first_hit = AfterFirstHit::all;
  const BeamModel m(p, LogOddsScale{}, 0.1);
  PlacedRay r;
  r.origin = {0.0, 0.05, 0.0};
  r.direction = {0, 0, 1};
  r.plane_normal = {0, 1, 0};
  r.bin_length_m = 1.0;
  r.intensities = {0, 0, 200};
  std::set<Key> bin2;
  for (const auto& [k, d] : updates_of(m, r)) {
    if (d == m.delta(200)) bin2.insert(k);
  }
  std::set<Key> want;
  for (int x = -13; x <= 12; ++x) want.insert({x, 0, 21});
  EXPECT_EQ(bin2, want);
}

TEST(MapBeam, FreeEvidenceStopsAtTheFirstStrongReturn) {
  BeamModelParams p;
  p.shape = BeamShape::laser;
  p.min_range_m = 0.0;
  p.hit_intensity = 90;
  const std::vector<std::uint8_t> bins = {10, 10, 200, 10, 200, 10};
  const auto run = [&](AfterFirstHit after) {
    p.after_first_hit = after;
    const BeamModel m(p, LogOddsScale{}, 0.1);
    std::vector<int> ys;
    for (const auto& [k, d] : updates_of(m, ray_along_y(bins, 0.1))) ys.push_back(std::get<1>(k));
    return ys;
  };
  EXPECT_EQ(run(AfterFirstHit::all), (std::vector<int>{0, 1, 2, 3, 4, 5}));
  EXPECT_EQ(run(AfterFirstHit::occupied_only), (std::vector<int>{0, 1, 2, 4}));
  EXPECT_EQ(run(AfterFirstHit::nothing), (std::vector<int>{0, 1, 2}));
}

TEST(MapBeam, OutOfPlaneSpreadUpdatesEachCellOnceWithTheTaper) {
  BeamModelParams p;
  p.in_plane_width_deg = 10.0;
  p.out_of_plane_width_deg = 30.0;
  p.min_range_m = 0.0;
  p.after_first_hit = AfterFirstHit::all;
  p.taper = BeamTaper::none;
  PlacedRay r = ray_along_y(std::vector<std::uint8_t>(40, 200), 0.1);  // to 4 m
  {
    const BeamModel m(p, LogOddsScale{}, 0.1);
    // The integrator reports bins in order; recover the bin from the cell's range.
    std::set<int> zs;
    const auto u = updates_of(m, r);
    std::set<Key> all;
    for (const auto& [k, d] : u) {
      EXPECT_EQ(d, m.delta(200));  // no taper: full weight everywhere
      zs.insert(std::get<2>(k));
      all.insert(k);
    }
    // At 4 m the spread is ±4·tan 15° = ±1.07 m: about ±10 cells of z.
    EXPECT_LE(*zs.begin(), -9);
    EXPECT_GE(*zs.rbegin(), 9);
    EXPECT_LT(*zs.rbegin(), 12);
    // Within one bin no cell repeats: integrate a one-bin ray and count.
    PlacedRay one = ray_along_y(std::vector<std::uint8_t>(40, 0), 0.1);
    one.intensities[35] = 200;
    std::set<Key> seen;
    std::size_t n = 0;
    m.integrate(one, [&](CellKey k, int d) {
      if (d != m.delta(200)) return;
      ++n;
      seen.insert(key(k));
    });
    EXPECT_EQ(n, seen.size());
    EXPECT_GT(n, 50u);
  }
  {
    p.taper = BeamTaper::gaussian;
    const BeamModel m(p, LogOddsScale{}, 0.1);
    PlacedRay one = ray_along_y(std::vector<std::uint8_t>(40, 0), 0.1);  // free, except...
    one.intensities[35] = 255;                                           // ...r = 3.55 m
    std::map<int, int> by_z;
    m.integrate(one, [&](CellKey k, int d) {
      if (d <= 0) return;
      auto& v = by_z[k.z];
      v = std::max(v, d);
    });
    ASSERT_TRUE(by_z.contains(0));
    EXPECT_EQ(by_z[0], m.delta(255));  // the beam axis: full weight
    // Towards the edges the weight falls to about half (the −3 dB edge).
    const int edge = by_z.rbegin()->second;
    EXPECT_LT(edge, by_z[0]);
    EXPECT_GE(edge, by_z[0] * 0.4);
  }
}

TEST(MapBeam, RefusesBadRays) {
  const BeamModel m(BeamModelParams{}, LogOddsScale{}, 0.1);
  PlacedRay good = ray_along_y(std::vector<std::uint8_t>(100, 200), 0.05);
  EXPECT_TRUE(m.accepts(good));
  auto bad = good;
  bad.origin.x = std::nan("");
  EXPECT_FALSE(m.accepts(bad));
  bad = good;
  bad.bin_length_m = 0.0;
  EXPECT_FALSE(m.accepts(bad));
  bad = good;
  bad.bin_length_m = 50.0;  // 5 km of ray
  EXPECT_FALSE(m.accepts(bad));
  bad = good;
  bad.direction = {0, 2, 0};
  EXPECT_FALSE(m.accepts(bad));
  bad = good;
  bad.plane_normal = {0, 1, 0};  // along the beam: no scan plane
  EXPECT_FALSE(m.accepts(bad));
  OctreeMap map;
  EXPECT_EQ(m.integrate_into(bad, map), 0u);
  EXPECT_TRUE(map.empty());
}

TEST(MapBeam, ParamsAreValidated) {
  BeamModelParams p;
  EXPECT_EQ(validate(p), "");
  p.inverse_model = {{0, 0.0}};
  EXPECT_NE(validate(p).find("strictly between 0 and 1"), std::string::npos);
  p.inverse_model = {{10, 0.4}, {10, 0.6}};
  EXPECT_NE(validate(p).find("must increase"), std::string::npos);
  p = {};
  p.in_plane_width_deg = -1;
  EXPECT_NE(validate(p), "");
  EXPECT_THROW(BeamModel(p, LogOddsScale{}, 0.1), std::invalid_argument);
  EXPECT_THROW(BeamModel(BeamModelParams{}, LogOddsScale{}, 0.0), std::invalid_argument);
}

std::vector<PlacedRay> random_rays(unsigned seed, int n) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::vector<PlacedRay> rays;
  for (int i = 0; i < n; ++i) {
    PlacedRay r;
    r.origin = {u(rng) * 5, u(rng) * 5, u(rng)};
    const double a = u(rng) * 3.14159;
    r.direction = {std::cos(a), std::sin(a), 0.0};
    r.plane_normal = {0, 0, 1};
    r.bin_length_m = 0.05;
    for (int b = 0; b < 200; ++b) {
      r.intensities.push_back(static_cast<std::uint8_t>(b > 150 ? 200 : rng() % 60));
    }
    rays.push_back(std::move(r));
  }
  return rays;
}

TEST(MapBeam, SameRaysSameOrderGiveAByteIdenticalMap) {
  BeamModelParams p;
  p.out_of_plane_width_deg = 8.0;
  const BeamModel m(p, LogOddsScale{}, 0.1);
  const auto rays = random_rays(9, 60);
  const auto build = [&] {
    OctreeMap map;
    for (const auto& r : rays) m.integrate_into(r, map);
    return encode_map(map.snapshot());
  };
  const auto a = build();
  const auto b = build();
  EXPECT_GT(a.size(), 200u);
  EXPECT_EQ(a, b);
  // And the octree and the array agree on every cell.
  OctreeMap octree;
  DenseArrayMap array(MapParams{}, {-170, -170, -40}, {340, 340, 80});
  for (const auto& r : rays) {
    m.integrate_into(r, octree);
    m.integrate_into(r, array);
  }
  EXPECT_EQ(array.outside_writes(), 0u);
  std::uint64_t known = 0;
  array.for_each_known_cell([&](CellKey k, std::uint8_t v) {
    ++known;
    ASSERT_EQ(octree.get(k), v);
  });
  EXPECT_EQ(known, octree.stats(true).known_cells);
}

}  // namespace
}  // namespace cavemap::mapping
