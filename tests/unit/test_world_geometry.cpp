// The worlds' geometry against hand-computed answers: ray casts, signed distances, normals,
// the cave's bend and rubble, and the wall samples the accuracy measure stands on.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "cavemap/sim/world/cave_world.hpp"
#include "cavemap/sim/world/pool_world.hpp"
#include "cavemap/sim/world/random.hpp"
#include "world_test_checks.hpp"

namespace {

using namespace cavemap::sim::world;
using namespace cavemap::test::world;

// ---- Pool ----

TEST(PoolWorld, CastsHitTheWallsFloorAndSurfaceWhereTheyAre) {
  const PoolWorld pool;
  const Vec3 o{12.5, 45.0, -3.0};
  auto h = pool.cast(o, {0, 1, 0}, 100.0);  // the deep end's wall, y = 50
  ASSERT_TRUE(h);
  EXPECT_NEAR(h->range_m, 5.0, 2e-3);
  expect_near(h->normal, {0, -1, 0}, 1e-3);
  EXPECT_EQ(h->material, Material::tile);

  h = pool.cast(o, {0, 0, -1}, 100.0);  // the deep floor, z = -5.3
  ASSERT_TRUE(h);
  EXPECT_NEAR(h->range_m, 2.3, 2e-3);
  expect_near(h->normal, {0, 0, 1}, 1e-3);

  h = pool.cast(o, {0, 0, 1}, 100.0);  // the water surface
  ASSERT_TRUE(h);
  EXPECT_NEAR(h->range_m, 3.0, 2e-3);
  EXPECT_EQ(h->material, Material::water_surface_calm);
  expect_near(h->normal, {0, 0, -1}, 1e-3);

  h = pool.cast(o, {1, 0, 0}, 100.0);  // the east wall, x = 25
  ASSERT_TRUE(h);
  EXPECT_NEAR(h->range_m, 12.5, 2e-3);

  h = pool.cast(o, {1, 0, 0}, 12.0);  // out of range
  EXPECT_FALSE(h);

  // A diagonal: from (12.5, 45) towards north-east at 45 degrees meets y = 50 at x = 17.5.
  h = pool.cast(o, {1, 1, 0}, 100.0);
  ASSERT_TRUE(h);
  EXPECT_NEAR(h->range_m, 5.0 * std::sqrt(2.0), 2e-3);
  expect_near(h->point, {17.5, 50.0, -3.0}, 2e-3);
}

TEST(PoolWorld, TheRampIsWhereTheProfileSaysAndItsNormalTilts) {
  const PoolWorld pool;
  // y = 25 is half-way down the ramp from 2.0 m (y = 18) to 5.3 m (y = 32): floor at -3.65.
  EXPECT_NEAR(pool.floor_z(25.0), -3.65, 1e-12);
  const auto h = pool.cast({12.5, 25.0, -1.0}, {0, 0, -1}, 10.0);
  ASSERT_TRUE(h);
  EXPECT_NEAR(h->range_m, 2.65, 2e-3);
  const double slope = 3.3 / 14.0;
  expect_near(h->normal, cavemap::mapping::normalized(Vec3{0.0, slope, 1.0}), 1e-3);
}

TEST(PoolWorld, SignedDistancesAreExactInsideAndOutside) {
  const PoolWorld pool;
  // In the water above the ramp: the surface is nearest (1 m); the nearest wall is the ramp,
  // 2.65 m below, square to a plane tilted by atan(3.3 / 14).
  EXPECT_NEAR(pool.water_distance({12.5, 25.0, -1.0}), 1.0, 1e-9);
  EXPECT_NEAR(pool.wall_distance({12.5, 25.0, -1.0}), 2.65 * std::cos(std::atan(3.3 / 14.0)), 1e-9);
  // Inside the tiles and the ground around: negative, and the distance to the pool.
  EXPECT_NEAR(pool.wall_signed_distance({12.5, 52.0, -1.0}), -2.0, 1e-9);
  EXPECT_NEAR(pool.wall_signed_distance({27.0, 53.0, -1.0}), -std::sqrt(13.0), 1e-9);
  EXPECT_NEAR(pool.wall_signed_distance({-1.0, 45.0, -1.0}), -1.0, 1e-9);
  EXPECT_NEAR(pool.wall_signed_distance({12.5, 45.0, -7.3}), -2.0, 1e-9);
  // In the air above the water: open space, but not water.
  EXPECT_GT(pool.wall_signed_distance({12.5, 45.0, 0.5}), 0.0);
  EXPECT_LT(pool.water_distance({12.5, 45.0, 0.5}), 0.0);
}

TEST(PoolWorld, NoRayStartsInsideTheTiles) {
  const PoolWorld pool;
  EXPECT_FALSE(pool.cast({12.5, 52.0, -1.0}, {0, -1, 0}, 10.0));
  EXPECT_FALSE(pool.cast({12.5, 45.0, 0.5}, {0, 0, -1}, 10.0));  // from the air
}

TEST(PoolWorld, WallSamplesLieOnTheWallsAndAddUpToTheirArea) {
  const PoolWorld pool;
  const double h = 0.25;
  const auto samples = pool.sample_walls(h);
  ASSERT_GT(samples.size(), 1000u);
  double area = 0.0, deep_floor = 0.0;
  for (const SurfaceSample& s : samples) {
    ASSERT_LT(std::abs(pool.wall_signed_distance(s.point)), 1e-3);
    ASSERT_LT(s.point.z, 0.0);
    ASSERT_NEAR(cavemap::mapping::norm(s.normal), 1.0, 1e-6);
    ASSERT_EQ(s.material, Material::tile);
    area += s.area_m2;
    if (s.point.z < -5.29 && s.point.y > 33.0 && s.point.y < 49.0 && s.point.x > 1.0 &&
        s.point.x < 24.0)
      deep_floor += 1.0;
  }
  // Within 2 %: along the pool's 170 m of edges, a cube crossed by both planes yields one
  // sample, not two (a strip about h/2 wide is lost: 1.3 % here, half that at h / 2).
  EXPECT_NEAR(area, pool.wall_area_m2(), 0.02 * pool.wall_area_m2());
  EXPECT_LT(area, pool.wall_area_m2());
  // A floor square to z: one sample per h^2.
  EXPECT_NEAR(deep_floor / (16.0 * 23.0), 1.0 / (h * h), 0.02 / (h * h));
}

TEST(PoolWorld, EveryPointOfTheWallsHasASampleNearby) {
  const PoolWorld pool;
  const double h = 0.25;
  const auto samples = pool.sample_walls(h);
  const std::uint64_t key = 77;
  for (std::uint64_t i = 0; i < 200; ++i) {
    // Random directions from a random point in the deep end, below the surface.
    const Vec3 o{2.0 + 21.0 * unit01(hash_combine(key, 3 * i)),
                 34.0 + 14.0 * unit01(hash_combine(key, 3 * i + 1)), -4.0};
    const Vec3 d{normal01(hash_combine(key, 1000 + i)), normal01(hash_combine(key, 2000 + i)),
                 -std::abs(normal01(hash_combine(key, 3000 + i)))};
    const auto hit = pool.cast(o, d, 100.0);
    ASSERT_TRUE(hit);
    double best = 1e9;
    for (const SurfaceSample& s : samples)
      best = std::min(best, cavemap::mapping::norm(s.point - hit->point));
    EXPECT_LT(best, 2.0 * h) << "no sample near " << hit->point.x << "," << hit->point.y;
  }
}

// ---- Sea cave ----

CaveOptions smooth_cave() {
  CaveOptions o;
  o.roughness_m = 0.0;
  o.rubble_per_m2 = 0.0;
  return o;
}

// The smooth section's half-width at height z, by hand from the options (the lower third).
double lower_half_width(const CaveOptions& o, double s, double z, double side_scale) {
  const double depth = o.depth_mouth_m + (o.depth_end_m - o.depth_mouth_m) * s / o.length_m;
  const double z_floor = -depth, z_lower = -depth * 2.0 / 3.0;
  const double f = (z - z_floor) / (z_lower - z_floor);
  return side_scale *
         (o.half_width_floor_m + f * (o.half_width_lower_top_m - o.half_width_floor_m));
}

TEST(CaveWorld, TheNarrowLowerThirdIsWhereTheSectionPutsIt) {
  const CaveWorld cave(smooth_cave());
  const CaveOptions& o = cave.options();
  const CaveStation st = cave.at(5.0);  // the first straight
  EXPECT_NEAR(st.heading_deg, o.mouth_heading_deg, 1e-9);
  const Vec3 p{st.centre.x, st.centre.y, -18.0};
  const Vec3 right{std::cos(st.heading_deg * kDeg), -std::sin(st.heading_deg * kDeg), 0.0};
  auto h = cave.cast(p, right, 20.0);
  ASSERT_TRUE(h);
  const double want_right = lower_half_width(o, 5.0, -18.0, 1.0 + o.asymmetry);
  EXPECT_NEAR(want_right, 2.2240, 1e-3);  // 1.1 * (1.8 + 0.8 * 1.833 / 6.611)
  EXPECT_NEAR(h->range_m, want_right, 2e-3);
  EXPECT_NEAR(cave.half_width(5.0, -18.0, 1.0), want_right, 1e-6);
  EXPECT_EQ(h->material, Material::rock);
  h = cave.cast(p, right * -1.0, 20.0);
  ASSERT_TRUE(h);
  EXPECT_NEAR(h->range_m, lower_half_width(o, 5.0, -18.0, 1.0 - o.asymmetry), 2e-3);
  // Steep: the lower wall is within 7 degrees of vertical (0.8 m out over 6.6 m up).
  const double steep =
      std::atan((o.half_width_lower_top_m - o.half_width_floor_m) / (o.depth_mouth_m / 3.0)) / kDeg;
  EXPECT_LT(steep, 7.0);
}

TEST(CaveWorld, TheUpperPartIsWiderAndSlopesDownFromTheSurface) {
  const CaveWorld cave(smooth_cave());
  const double s = 10.0;
  const double lower = cave.half_width(s, -15.0, 1.0);
  const double mid = cave.half_width(s, -8.0, 1.0);
  const double top = cave.half_width(s, -0.5, 1.0);
  EXPECT_GT(mid, lower + 1.5);
  EXPECT_GT(top, mid + 1.0);
  // At the surface: the stated half-width, on the wider (right) side.
  EXPECT_NEAR(cave.half_width(s, 0.0, 1.0), 8.0 * 1.1, 1e-3);
  // The floor: about 20 m down at the mouth, a little less at the back.
  EXPECT_NEAR(cave.floor_z(0.0, 5.0), -20.0, 1e-9);
  EXPECT_NEAR(cave.floor_z(60.0, 5.0), -18.0, 1e-9);
  const CaveStation st = cave.at(s);
  const auto down = cave.cast({st.centre.x, st.centre.y, -10.0}, {0, 0, -1}, 30.0);
  ASSERT_TRUE(down);
  EXPECT_NEAR(down->point.z, cave.floor_z(s, 0.0), 2e-3);
}

TEST(CaveWorld, SignsAndDistances) {
  const CaveWorld cave(smooth_cave());
  const CaveStation st = cave.at(20.0);
  const Vec3 right{std::cos(st.heading_deg * kDeg), -std::sin(st.heading_deg * kDeg), 0.0};
  const Vec3 mid{st.centre.x, st.centre.y, -10.0};
  EXPECT_GT(cave.water_distance(mid), 2.0);
  EXPECT_LT(cave.wall_signed_distance(mid + right * 15.0), -3.0);     // in the cave's wall
  EXPECT_LT(cave.wall_signed_distance({mid.x, mid.y, -23.0}), -2.0);  // under its floor
  EXPECT_LT(cave.wall_signed_distance(cave.at(65.0).centre + Vec3{0, 0, -10}), -4.0);  // past
                                                                                       // the back
  // Outside the mouth: the open sea, down to its seabed.
  const Vec3 sea = cave.at(-20.0).centre;
  EXPECT_GT(cave.water_distance({sea.x + 10.0, sea.y, -10.0}), 5.0);
  EXPECT_EQ(cave.material_at({sea.x, sea.y, -22.9}), Material::sand);
}

TEST(CaveWorld, TheCaveBendsGently) {
  const CaveWorld cave;
  const CaveOptions& o = cave.options();
  EXPECT_NEAR(cave.at(55.0).heading_deg, o.mouth_heading_deg + o.bend_deg, 1e-9);
  EXPECT_NEAR(cave.at(30.0).heading_deg, o.mouth_heading_deg + o.bend_deg / 2.0, 1e-9);
  // The cave is where its bent centre line is, not where its first straight points.
  const Vec3 bent = cave.at(55.0).centre + Vec3{0, 0, -15.0};
  const double h0 = o.mouth_heading_deg * kDeg;
  const Vec3 straight = Vec3{std::sin(h0), std::cos(h0), 0.0} * 55.0 + Vec3{0, 0, -15.0};
  EXPECT_GT(cave.wall_signed_distance(bent), 1.0);
  EXPECT_LT(cave.wall_signed_distance(straight), -3.0);
  EXPECT_GT(cavemap::mapping::norm(bent - straight), 10.0);
  // locate() inverts at().
  for (double s : {3.0, 17.0, 30.0, 44.0, 58.0}) {
    const CaveStation st = cave.at(s);
    const Vec3 right{std::cos(st.heading_deg * kDeg), -std::sin(st.heading_deg * kDeg), 0.0};
    const CaveStation back = cave.locate(st.centre + right * 1.5);
    EXPECT_NEAR(back.s_m, s, 1e-6);
    EXPECT_NEAR(back.u_m, 1.5, 1e-6);
  }
  // along(), the distance functions' trigonometry-free form, agrees with locate() everywhere:
  // out at sea, on the straights, on the bend and beyond its ends, left and right, for bends
  // either way.
  for (const double bend : {25.0, -40.0}) {
    CaveOptions ob;
    ob.bend_deg = bend;
    const CaveWorld c(ob);
    const Aabb b = c.truth_bounds();
    for (int i = 0; i < 20000; ++i) {
      const auto u = static_cast<std::uint64_t>(i);
      const Vec3 p{b.lo.x - 20.0 + (b.hi.x - b.lo.x + 40.0) * unit01(mix64(3 * u)),
                   b.lo.y - 20.0 + (b.hi.y - b.lo.y + 40.0) * unit01(mix64(3 * u + 1)), -5.0};
      const CaveStation st = c.locate(p);
      const CaveWorld::Along a = c.along(p);
      ASSERT_NEAR(a.s, st.s_m, 1e-9) << p.x << " " << p.y;
      ASSERT_NEAR(a.u, st.u_m, 1e-9) << p.x << " " << p.y;
    }
  }
}

TEST(CaveWorld, RubbleLiesOnTheFloor) {
  const CaveWorld cave;
  ASSERT_GT(cave.rubble().size(), 40u);
  int hits = 0, on_rubble = 0, raised = 0;
  for (double s = 1.0; s < 59.0; s += 0.25) {
    const CaveStation st = cave.at(s);
    const auto h = cave.cast({st.centre.x, st.centre.y, -12.0}, {0, 0, -1}, 20.0);
    if (!h) continue;
    ++hits;
    if (h->material == Material::rubble) ++on_rubble;
    if (h->point.z > cave.floor_z(s, 0.0) + 0.2) ++raised;
  }
  EXPECT_GT(hits, 200);
  EXPECT_GT(on_rubble, hits / 10);
  EXPECT_GT(raised, hits / 10);
  // Different seeds, different rubble; the same seed, the same.
  CaveOptions other;
  other.seed = 2;
  EXPECT_NE(CaveWorld(other).rubble().front().centre.x, cave.rubble().front().centre.x);
  EXPECT_EQ(CaveWorld().rubble().front().centre.x, cave.rubble().front().centre.x);
}

TEST(CaveWorld, RoughWallsStayWithinTheirAmplitude) {
  const CaveWorld rough;
  const CaveWorld smooth(smooth_cave());
  int differ = 0;
  for (double s = 2.0; s < 58.0; s += 1.0) {
    const CaveStation st = rough.at(s);
    const Vec3 right{std::cos(st.heading_deg * kDeg), -std::sin(st.heading_deg * kDeg), 0.0};
    const Vec3 p{st.centre.x, st.centre.y, -16.0};
    const auto a = rough.cast(p, right, 20.0);
    const auto b = smooth.cast(p, right, 20.0);
    ASSERT_TRUE(a && b);
    // Displaced along the normal by at most the amplitude; the wall is nearly vertical.
    EXPECT_LT(std::abs(a->range_m - b->range_m), 0.25 / std::cos(10.0 * kDeg) + 2e-3);
    if (std::abs(a->range_m - b->range_m) > 0.02) ++differ;
  }
  EXPECT_GT(differ, 20);
}

TEST(CaveWorld, TheTracersStepNeverLeavesTheWater) {
  const CaveWorld cave;
  const std::uint64_t key = 99;
  int tested = 0;
  double max_gradient = 0.0;
  for (std::uint64_t i = 0; i < 4000; ++i) {
    const double s = 60.0 * unit01(hash_combine(key, i));
    const CaveStation st = cave.at(s);
    const Vec3 right{std::cos(st.heading_deg * kDeg), -std::sin(st.heading_deg * kDeg), 0.0};
    const Vec3 p = st.centre + right * (8.0 * (unit01(hash_combine(key, i + 10000)) - 0.5)) +
                   Vec3{0, 0, -20.0 * unit01(hash_combine(key, i + 20000))};
    if (cave.water_distance(p) <= 0.0) continue;
    ++tested;
    const Vec3 d = cavemap::mapping::normalized(Vec3{normal01(hash_combine(key, i + 30000)),
                                                     normal01(hash_combine(key, i + 40000)),
                                                     normal01(hash_combine(key, i + 50000))});
    const double step = cave.trace_distance(p);
    EXPECT_GE(step, 0.0);
    ASSERT_GE(cave.water_distance(p + d * step), -1e-9) << "stepped out of the water at " << i;
    // The slope bound holds (finite differences of the wall distance).
    const double h = 1e-3;
    const double g =
        std::abs(cave.wall_signed_distance(p + d * h) - cave.wall_signed_distance(p - d * h)) /
        (2.0 * h);
    max_gradient = std::max(max_gradient, g);
  }
  EXPECT_GT(tested, 1500);
  EXPECT_LE(max_gradient, cave.lipschitz());
}

TEST(CaveWorld, WallDistanceAgreesWithTheSampledSurface) {
  const CaveWorld cave;
  const double h = 0.25;
  const auto samples = cave.sample_walls(h);
  ASSERT_GT(samples.size(), 10000u);
  for (const SurfaceSample& s : samples) {
    ASSERT_LT(std::abs(cave.wall_signed_distance(s.point)), 1e-3);
    ASSERT_TRUE(cave.in_truth_region(s.point));
  }
  const std::uint64_t key = 5;
  for (std::uint64_t i = 0; i < 40; ++i) {
    const SurfaceSample& base = samples[static_cast<std::size_t>(
        unit01(hash_combine(key, i)) * static_cast<double>(samples.size()))];
    const double off = 0.05 + 0.5 * unit01(hash_combine(key, i + 100));
    const Vec3 p = base.point + base.normal * off;
    double brute = 1e9;
    for (const SurfaceSample& s : samples)
      brute = std::min(brute, cavemap::mapping::norm(s.point - p));
    // The samples sit up to half a lattice diagonal apart from the nearest surface point.
    EXPECT_NEAR(cave.wall_distance(p), brute, 0.5 * std::sqrt(3.0) * h + 0.05 * off)
        << "at offset " << off;
  }
}

}  // namespace
