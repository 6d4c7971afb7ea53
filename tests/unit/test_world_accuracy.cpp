// The map-accuracy measure on constructed cases whose answers are known exactly, and on the
// pool's ground truth.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <set>
#include <tuple>
#include <vector>

#include "cavemap/sim/world/accuracy.hpp"
#include "cavemap/sim/world/pool_world.hpp"

namespace {

using namespace cavemap::sim::world;

// A 10 m x 10 m square patch of wall in the plane z = 0, sampled every 5 cm.
TruthSurface patch() {
  TruthSurface t;
  t.spacing_m = 0.05;
  for (int j = 0; j < 200; ++j)
    for (int i = 0; i < 200; ++i)
      t.samples.push_back(
          {{0.025 + 0.05 * i, 0.025 + 0.05 * j, 0.0}, {0, 0, 1}, 0.0025, Material::rock});
  t.distance = [](Vec3 p) {
    const double dx = std::max({0.0, -p.x, p.x - 10.0});
    const double dy = std::max({0.0, -p.y, p.y - 10.0});
    return std::sqrt(dx * dx + dy * dy + p.z * p.z);
  };
  return t;
}

// The patch's perfect map at 0.1 m: one layer of cells centred on it, moved by `shift`.
std::vector<Vec3> patch_map(Vec3 shift) {
  std::vector<Vec3> cells;
  for (int j = 0; j < 100; ++j)
    for (int i = 0; i < 100; ++i)
      cells.push_back(Vec3{0.05 + 0.1 * i, 0.05 + 0.1 * j, 0.0} + shift);
  return cells;
}

TEST(Accuracy, APerfectMapIsOneAndOne) {
  const TruthSurface t = patch();
  const auto r = measure_accuracy(t, patch_map({}), 0.1);
  ASSERT_TRUE(r) << r.error();
  EXPECT_DOUBLE_EQ(r->coverage, 1.0);
  EXPECT_DOUBLE_EQ(r->precision, 1.0);
  EXPECT_EQ(r->occupied_cells, 10000u);
  EXPECT_EQ(r->surface_samples, 40000u);
  EXPECT_NEAR(r->wall_area_m2, 100.0, 1e-9);
  EXPECT_DOUBLE_EQ(r->tolerance_m, 0.2);
}

TEST(Accuracy, AMapShiftedAlongTheWallLosesItsEdges) {
  const TruthSurface t = patch();
  const auto r = measure_accuracy(t, patch_map({1.0, 0.0, 0.0}), 0.1);
  ASSERT_TRUE(r) << r.error();
  // Cells now span x in [1.05, 10.95]. A sample at x (and 0.025 off a centre in y) is covered
  // when (1.05 - x)^2 + 0.025^2 <= 0.2^2, i.e. x >= 0.8516: the samples from x = 0.875 on,
  // 183 columns of 200.
  EXPECT_NEAR(r->coverage, 183.0 / 200.0, 1e-12);
  // A cell is within 0.2 of the patch when x <= 10.2: centres 1.05 .. 10.15, 92 columns of 100.
  EXPECT_DOUBLE_EQ(r->precision, 92.0 / 100.0);
}

TEST(Accuracy, AMapShiftedOffTheWallIsRightUntilTheTolerance) {
  const TruthSurface t = patch();
  const auto within = measure_accuracy(t, patch_map({0.0, 0.0, 0.15}), 0.1);
  ASSERT_TRUE(within);
  EXPECT_DOUBLE_EQ(within->coverage, 1.0);
  EXPECT_DOUBLE_EQ(within->precision, 1.0);
  const auto beyond = measure_accuracy(t, patch_map({0.0, 0.0, 0.25}), 0.1);
  ASSERT_TRUE(beyond);
  EXPECT_DOUBLE_EQ(beyond->coverage, 0.0);
  EXPECT_DOUBLE_EQ(beyond->precision, 0.0);
  // A wider tolerance takes it back.
  const auto wide = measure_accuracy(t, patch_map({0.0, 0.0, 0.25}), 0.1, {3.0});
  ASSERT_TRUE(wide);
  EXPECT_DOUBLE_EQ(wide->coverage, 1.0);
}

TEST(Accuracy, AnEmptyMapCoversNothingAndClaimsNothing) {
  const TruthSurface t = patch();
  const auto r = measure_accuracy(t, {}, 0.1);
  ASSERT_TRUE(r);
  EXPECT_EQ(r->coverage, 0.0);
  EXPECT_EQ(r->precision, 0.0);
  EXPECT_EQ(r->occupied_cells, 0u);
  EXPECT_EQ(r->covered_samples, 0u);
}

TEST(Accuracy, HalfAMapHalfCovers) {
  const TruthSurface t = patch();
  std::vector<Vec3> cells = patch_map({});
  // Keep the cells with x < 5; and add 100 cells floating a metre off the wall.
  std::erase_if(cells, [](Vec3 c) { return c.x > 5.0; });
  for (int i = 0; i < 100; ++i) cells.push_back({0.05 + 0.1 * i, 5.0, 1.0});
  const auto r = measure_accuracy(t, cells, 0.1);
  ASSERT_TRUE(r);
  // The last cells are centred at x = 4.95: samples with x <= 4.95 + sqrt(0.2^2 - 0.025^2)
  // = 5.148 are covered, x up to 5.125, 103 columns of 200.
  EXPECT_NEAR(r->coverage, 103.0 / 200.0, 1e-12);
  EXPECT_DOUBLE_EQ(r->precision, 5000.0 / 5100.0);
}

TEST(Accuracy, TheMeterOneCellAtATimeAgreesWithTheList) {
  const TruthSurface t = patch();
  const auto cells = patch_map({0.3, -0.7, 0.05});
  auto meter = AccuracyMeter::create(t, 0.1);
  ASSERT_TRUE(meter);
  for (const Vec3& c : cells) ASSERT_TRUE(meter->add(c));
  const AccuracyReport a = meter->report();
  const auto b = measure_accuracy(t, cells, 0.1);
  ASSERT_TRUE(b);
  EXPECT_EQ(a.coverage, b->coverage);
  EXPECT_EQ(a.precision, b->precision);
}

TEST(Accuracy, BadInputIsRefusedWithAReason) {
  const TruthSurface t = patch();
  auto r = measure_accuracy(t, patch_map({}), 0.0);
  ASSERT_FALSE(r);
  EXPECT_NE(r.error().find("cell size"), std::string::npos);
  r = measure_accuracy(t, patch_map({}), std::numeric_limits<double>::quiet_NaN());
  ASSERT_FALSE(r);
  r = measure_accuracy(t, patch_map({}), 0.1, {-1.0});
  ASSERT_FALSE(r);
  EXPECT_NE(r.error().find("tolerance"), std::string::npos);
  std::vector<Vec3> cells = patch_map({});
  cells[17].y = std::numeric_limits<double>::infinity();
  r = measure_accuracy(t, cells, 0.1);
  ASSERT_FALSE(r);
  EXPECT_NE(r.error().find("cell 17"), std::string::npos);
  cells[17].y = 1e9;  // a billion metres: a pose bug, not a cell
  r = measure_accuracy(t, cells, 0.1);
  ASSERT_FALSE(r);
  TruthSurface no_distance = t;
  no_distance.distance = nullptr;
  EXPECT_FALSE(AccuracyMeter::create(no_distance, 0.1));
}

TEST(Accuracy, PrecisionAtEachDistanceAndTheFalsePositivesByCause) {
  // The patch is a floor (rock below z = 0) under 5 m of water. Six cells above its middle:
  //   z = 0.05 (on it), 0.35 and 0.75 (in the water), −0.5 (in the rock), 5.1 (in the water,
  //   within the tolerance of the surface) and 5.5 (in the air).
  TruthSurface t = patch();
  t.signed_distance = [](Vec3 p) { return p.z; };
  t.water_surface_z = 5.0;
  const std::vector<Vec3> cells = {{5, 5, 0.05}, {5, 5, 0.35}, {5, 5, 0.75},
                                   {5, 5, -0.5}, {5, 5, 5.1},  {5, 5, 5.5}};
  const auto r = measure_accuracy(t, cells, 0.1);
  ASSERT_TRUE(r);
  EXPECT_EQ(r->precise_cells, 1u);
  EXPECT_DOUBLE_EQ(r->precision, 1.0 / 6.0);
  // Within 0.2 m: the first; 0.5 m: and 0.35, −0.5; 1 m: and 0.75.
  EXPECT_DOUBLE_EQ(r->precision_at[0], 1.0 / 6.0);
  EXPECT_DOUBLE_EQ(r->precision_at[1], 3.0 / 6.0);
  EXPECT_DOUBLE_EQ(r->precision_at[2], 4.0 / 6.0);
  EXPECT_EQ(r->false_positives.above_water, 1u);
  EXPECT_EQ(r->false_positives.behind_wall, 1u);
  EXPECT_EQ(r->false_positives.open_water, 3u);
  // Without a signed distance nothing is known to be behind a wall.
  t.signed_distance = nullptr;
  const auto u = measure_accuracy(t, cells, 0.1);
  ASSERT_TRUE(u);
  EXPECT_EQ(u->false_positives.behind_wall, 0u);
  EXPECT_EQ(u->false_positives.open_water, 4u);
  // An empty map: nothing within any distance.
  const auto e = measure_accuracy(t, {}, 0.1);
  ASSERT_TRUE(e);
  EXPECT_EQ(e->precision_at[2], 0.0);
}

TEST(Accuracy, CoverageOfTheVisibleSets) {
  // The patch's samples with x < 5 fan visible, those with x < 2.5 in-plane visible as well;
  // the map is the perfect one's cells with x < 3.
  const TruthSurface t = patch();
  std::vector<std::uint8_t> flags(t.samples.size(), 0);
  for (std::size_t i = 0; i < t.samples.size(); ++i) {
    const double x = t.samples[i].point.x;
    if (x < 5.0) flags[i] |= kVisibleInFan;
    if (x < 2.5) flags[i] |= kVisibleInPlane;
  }
  std::vector<Vec3> cells = patch_map({});
  std::erase_if(cells, [](Vec3 c) { return c.x > 3.0; });
  auto meter = AccuracyMeter::create(t, 0.1);
  ASSERT_TRUE(meter);
  for (const Vec3& c : cells) ASSERT_TRUE(meter->add(c));
  meter->set_visibility(&flags);
  const AccuracyReport r = meter->report();
  EXPECT_NEAR(r.in_plane_area_m2, 25.0, 1e-9);
  EXPECT_NEAR(r.fan_area_m2, 50.0, 1e-9);
  EXPECT_DOUBLE_EQ(r.coverage_in_plane, 1.0);
  // The last cells are centred at x = 2.95: samples up to 2.95 + 0.198 are covered, x up to
  // 3.125, 63 of the 100 fan-visible columns and 63 of all 200.
  EXPECT_NEAR(r.coverage_fan, 63.0 / 100.0, 1e-12);
  EXPECT_NEAR(r.coverage, 63.0 / 200.0, 1e-12);
  // Flags of another truth (a different length) are not used.
  std::vector<std::uint8_t> wrong(10, kVisibleInFan | kVisibleInPlane);
  meter->set_visibility(&wrong);
  const AccuracyReport w = meter->report();
  EXPECT_EQ(w.fan_area_m2, 0.0);
  EXPECT_EQ(w.coverage_fan, 0.0);
  EXPECT_EQ(w.coverage_in_plane, 0.0);
  EXPECT_NEAR(w.coverage, 63.0 / 200.0, 1e-12);
}

// The pool, mapped perfectly at 0.25 m (every cell that holds a piece of the true wall), then
// shifted 0.75 m east: the long side walls drop out of both figures.
TEST(Accuracy, ThePoolsPerfectMapAndItsShiftedCopy) {
  const PoolWorld pool;
  const double cell = 0.25, offset = 0.1;  // a lattice whose cell faces miss the walls
  const TruthSurface truth = truth_of(pool, cell / 2.0);
  std::set<std::tuple<long, long, long>> keys;
  for (const SurfaceSample& s : truth.samples) {
    const auto k = [&](double v) { return static_cast<long>(std::floor((v - offset) / cell)); };
    keys.insert({k(s.point.x), k(s.point.y), k(s.point.z)});
  }
  std::vector<Vec3> perfect, shifted;
  for (const auto& [i, j, k] : keys) {
    const auto c = [&](long n) { return offset + (static_cast<double>(n) + 0.5) * cell; };
    perfect.push_back({c(i), c(j), c(k)});
    shifted.push_back({c(i) + 0.75, c(j), c(k)});
  }
  const auto p = measure_accuracy(truth, perfect, cell);
  ASSERT_TRUE(p);
  EXPECT_DOUBLE_EQ(p->coverage, 1.0);
  EXPECT_DOUBLE_EQ(p->precision, 1.0);
  EXPECT_NEAR(p->wall_area_m2, pool.wall_area_m2(), 0.02 * pool.wall_area_m2());

  const auto s = measure_accuracy(truth, shifted, cell);
  ASSERT_TRUE(s);
  // Expected, by area: the two long sides (each the pool's cross-section below the surface,
  // 182.5 m^2) are no longer covered, nor the 0.25 m of floor and end walls nearest the west
  // side (1 % of them): 1 - (365 + 0.01 (1259.6 + 182.5)) / 1807.1 = 0.790.
  const PoolOptions& o = pool.options();
  const double side =
      o.shallow_depth_m * o.shallow_end_m +
      (o.deep_start_m - o.shallow_end_m) * (o.shallow_depth_m + o.deep_depth_m) / 2.0 +
      o.deep_depth_m * (o.length_m - o.deep_start_m);
  const double total = pool.wall_area_m2();
  const double strip = 0.25 / o.width_m * (total - 2.0 * side);
  EXPECT_NEAR(s->coverage, 1.0 - (2.0 * side + strip) / total, 0.02);
  // And the cells: the east wall's are now in the ground and the west wall's in open water,
  // except where the floor is within 0.5 m of them; a cell per 0.0625 m^2 of near-square wall.
  const double west_kept = 0.5 * o.length_m;  // a 0.5 m strip above the floor
  const double bad_area = side + (side - west_kept) + 0.25 / o.width_m * (total - 2.0 * side);
  EXPECT_NEAR(s->precision, 1.0 - bad_area / total, 0.03);
  EXPECT_LT(s->coverage, 0.82);
  EXPECT_LT(s->precision, 0.85);
}

}  // namespace
