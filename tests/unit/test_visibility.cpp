// What a survey could see (visibility.hpp), ray-cast in small worlds whose answers follow from
// the geometry: a flat wall 10 m in front of a head 5 m deep, with and without a block in
// front of it, and the pool for the survey-wide sets.
#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <memory>
#include <numbers>
#include <vector>

#include "cavemap/sim/world/pool_world.hpp"
#include "cavemap/sim/world/survey.hpp"
#include "cavemap/sim/world/visibility.hpp"
#include "world_test_checks.hpp"

namespace {

using namespace cavemap::sim::world;
using namespace cavemap::test::world;

// A rock wall, the plane y = 10, and optionally a 2 m cube of rock centred at (0, 5.5, −5) with
// 1 m of depth (y 5..6), between it and the head.
class WallWorld final : public World {
 public:
  explicit WallWorld(bool block) : block_(block) {}
  [[nodiscard]] std::string_view name() const override { return "wall"; }
  [[nodiscard]] double wall_signed_distance(Vec3 p) const override {
    double d = 10.0 - p.y;
    if (block_) {
      const Vec3 q{std::abs(p.x) - 1.0, std::abs(p.y - 5.5) - 0.5, std::abs(p.z + 5.0) - 1.0};
      const Vec3 out{std::max(q.x, 0.0), std::max(q.y, 0.0), std::max(q.z, 0.0)};
      d = std::min(d, cavemap::mapping::norm(out) + std::min(std::max({q.x, q.y, q.z}), 0.0));
    }
    return d;
  }
  [[nodiscard]] Material wall_material_at(Vec3) const override { return Material::rock; }
  [[nodiscard]] Material surface_material() const override { return Material::water_surface_calm; }
  [[nodiscard]] Aabb truth_bounds() const override { return {{-20, -20, -30}, {20, 20, 0}}; }
  [[nodiscard]] GeoPoint anchor() const override { return {}; }

 private:
  bool block_;
};

// Samples on the wall y = 10 every 5 cm over x in [x0, x1), z in [z0, z1), each 25 cm².
TruthSurface wall_truth(double x0, double x1, double z0, double z1) {
  TruthSurface t;
  t.spacing_m = 0.05;
  for (double z = z0 + 0.025; z < z1; z += 0.05)
    for (double x = x0 + 0.025; x < x1; x += 0.05)
      t.samples.push_back({{x, 10.0, z}, {0, -1, 0}, 0.0025, Material::rock});
  t.distance = [](Vec3 p) { return std::abs(10.0 - p.y); };
  return t;
}

const Vec3 kHead{0.0, 0.0, -5.0};

// The beam at bearing `deg` from +y (towards +x), in the horizontal plane.
Beam beam_at_bearing(double deg, Vec3 origin = kHead) {
  return {origin, {std::sin(deg * kDeg), std::cos(deg * kDeg), 0.0}, {0, 0, 1}};
}

// The flag of the sample nearest p.
std::uint8_t flag_at(const TruthSurface& t, const SurfaceVisibility& v, Vec3 p) {
  std::size_t best = 0;
  double best_d = 1e300;
  for (std::size_t i = 0; i < t.samples.size(); ++i) {
    const Vec3 d = t.samples[i].point - p;
    if (cavemap::mapping::dot(d, d) < best_d) {
      best_d = cavemap::mapping::dot(d, d);
      best = i;
    }
  }
  return v.flags()[best];
}

TEST(Visibility, OnePingSeesAStripInPlaneAndAColumnOverTheFan) {
  const WallWorld world(false);
  const TruthSurface t = wall_truth(-1.0, 1.0, -10.0, 0.0);
  SurfaceVisibility v(world, t);
  v.add_ping(beam_at_bearing(0.0));
  EXPECT_GT(v.casts(), 0u);
  const std::uint8_t both = kVisibleInPlane | kVisibleInFan;
  EXPECT_EQ(flag_at(t, v, {0, 10, -5}), both);
  EXPECT_EQ(flag_at(t, v, {0, 10, -5.3}), kVisibleInFan) << "0.3 m off the scan plane";
  EXPECT_EQ(flag_at(t, v, {0, 10, -7}), kVisibleInFan) << "11.3° below the plane";
  EXPECT_EQ(flag_at(t, v, {0, 10, -2}), kVisibleInFan) << "16.7° above it";
  EXPECT_EQ(flag_at(t, v, {0, 10, -9}), 0) << "21.8° below: outside the ±17.5° fan";
  EXPECT_EQ(flag_at(t, v, {0.5, 10, -5}), 0) << "2.9° to the side: the next pings' part";
  // Every flag within the geometry: in plane within half a bearing step (±0.9°, 0.157 m at
  // 10 m) and on the plane, over the fan within ±17.5° (3.15 m), each plus the mark radius.
  std::size_t in_plane = 0, fan = 0;
  for (std::size_t i = 0; i < t.samples.size(); ++i) {
    const Vec3 p = t.samples[i].point;
    const std::uint8_t f = v.flags()[i];
    if (f == 0) continue;
    EXPECT_NE(f & kVisibleInFan, 0) << "in-plane visible is fan visible";
    EXPECT_LE(std::abs(p.x), 10.0 * std::tan(0.9 * kDeg) + 0.1 + 1e-9);
    EXPECT_LE(std::abs(p.z + 5.0), 10.0 * std::tan(17.5 * kDeg) + 0.1 + 1e-9);
    ++fan;
    if ((f & kVisibleInPlane) != 0) {
      ++in_plane;
      EXPECT_LE(std::abs(p.z + 5.0), 0.1 + 1e-9);
    }
  }
  EXPECT_GT(in_plane, 0u);
  EXPECT_GT(fan, 10 * in_plane);
  EXPECT_NEAR(v.area_m2(kVisibleInPlane), 0.0025 * static_cast<double>(in_plane), 1e-12);
  EXPECT_NEAR(v.area_m2(kVisibleInFan), 0.0025 * static_cast<double>(fan), 1e-12);
  // The in-plane set alone when the fan is not wanted.
  SurfaceVisibility plane_only(world, t, {.fan = false});
  plane_only.add_ping(beam_at_bearing(0.0));
  EXPECT_EQ(plane_only.area_m2(kVisibleInPlane), v.area_m2(kVisibleInPlane));
  EXPECT_EQ(plane_only.area_m2(kVisibleInFan), v.area_m2(kVisibleInPlane));
  EXPECT_LT(plane_only.casts(), v.casts());
}

TEST(Visibility, ConsecutivePingsTileThePlaneAndTheFanWithoutHoles) {
  // Eleven pings 1.8° apart, −9° .. 9°: 1.58 m either side at 10 m, more than the samples'
  // ±1 m. Every sample within 5 cm of the scan plane is in-plane visible, and every one
  // within 17° of it (3.06 m) fan visible: rays 10 cm apart and a 10 cm mark radius leave
  // no sample between them.
  const WallWorld world(false);
  const TruthSurface t = wall_truth(-1.0, 1.0, -10.0, 0.0);
  SurfaceVisibility v(world, t);
  for (int k = -5; k <= 5; ++k) v.add_ping(beam_at_bearing(1.8 * k));
  std::size_t holes = 0, strip = 0;
  for (std::size_t i = 0; i < t.samples.size(); ++i) {
    const Vec3 p = t.samples[i].point;
    const double elevation = std::atan2(std::abs(p.z + 5.0), 10.0);
    if (std::abs(p.z + 5.0) < 0.05) {
      ++strip;
      if ((v.flags()[i] & kVisibleInPlane) == 0) ++holes;
    }
    if (elevation < 17.0 * kDeg && (v.flags()[i] & kVisibleInFan) == 0) ++holes;
  }
  EXPECT_EQ(strip, 2u * 40u);
  EXPECT_EQ(holes, 0u);
}

TEST(Visibility, WallsMetTooObliquelyAreNotVisible) {
  // A strip of wall along the scan plane, x in [−20, 20). At bearing α from the wall's normal
  // the axis meets it at x = 10 tan α with incidence α.
  const WallWorld world(false);
  const TruthSurface t = wall_truth(-20.0, 20.0, -5.05, -4.95);
  const auto seen_at = [&](double alpha) {
    SurfaceVisibility v(world, t, {.max_incidence_deg = 45.0, .fan = false});
    v.add_ping(beam_at_bearing(alpha));
    return v.area_m2(kVisibleInPlane);
  };
  EXPECT_GT(seen_at(40.0), 0.0);
  EXPECT_EQ(seen_at(50.0), 0.0);
  // With the default 75° both are.
  SurfaceVisibility v(world, t, {.fan = false});
  v.add_ping(beam_at_bearing(50.0));
  EXPECT_GT(v.area_m2(kVisibleInPlane), 0.0);
  EXPECT_NE(flag_at(t, v, {10.0 * std::tan(50.0 * kDeg), 10.0, -5.0}), 0);
}

TEST(Visibility, OnlyBetweenTheNearFieldAndTheMaximumRange) {
  const WallWorld world(false);
  const TruthSurface t = wall_truth(-1.0, 1.0, -10.0, 0.0);
  const auto area = [&](VisibilityOptions o) {
    SurfaceVisibility v(world, t, o);
    v.add_ping(beam_at_bearing(0.0));
    return v.area_m2(kVisibleInFan);
  };
  EXPECT_GT(area({}), 0.0);
  EXPECT_EQ(area({.near_m = 12.0}), 0.0) << "the wall is nearer than the near field";
  EXPECT_EQ(area({.max_range_m = 9.5}), 0.0) << "and beyond the range";
  // With a 10.2 m range only the fan's middle reaches it (10 / cos ψ <= 10.2: |ψ| <= 11.4°).
  SurfaceVisibility v(world, t, {.max_range_m = 10.2});
  v.add_ping(beam_at_bearing(0.0));
  EXPECT_NE(flag_at(t, v, {0, 10, -6.5}), 0);
  EXPECT_EQ(flag_at(t, v, {0, 10, -7.5}), 0);
}

TEST(Visibility, NothingBehindABlockIsVisible) {
  // The block's face at y = 5 spans ±1 m about the head's depth: it hides the wall behind
  // it from z = −7 to −3 (±11.3°); the rest of the fan still reaches the wall.
  const WallWorld world(true);
  TruthSurface t = wall_truth(-1.0, 1.0, -10.0, 0.0);
  const std::size_t wall_samples = t.samples.size();
  for (double z = -5.975; z < -4.0; z += 0.05)
    for (double x = -0.975; x < 1.0; x += 0.05)
      t.samples.push_back({{x, 5.0, z}, {0, -1, 0}, 0.0025, Material::rock});
  SurfaceVisibility v(world, t);
  v.add_ping(beam_at_bearing(0.0));
  EXPECT_EQ(flag_at(t, v, {0, 5, -5}), kVisibleInPlane | kVisibleInFan) << "the block's face";
  for (std::size_t i = 0; i < wall_samples; ++i) {
    const Vec3 p = t.samples[i].point;
    if (p.z > -6.9 && p.z < -3.1) {
      EXPECT_EQ(v.flags()[i], 0) << p.x << " " << p.z;
    }
  }
  EXPECT_EQ(flag_at(t, v, {0, 10, -2.5}), kVisibleInFan);
  EXPECT_EQ(flag_at(t, v, {0, 10, -7.5}), kVisibleInFan);
}

TEST(Visibility, TheWaterSurfaceIsNotAWall) {
  // From 1 m deep the fan's upper part (above 5.7°) meets the surface before the wall, from
  // 3.2 m out (17.5°) to the wall. A line of samples 5 cm below the surface over that stretch
  // would be marked by the surface's hits if the surface counted.
  const WallWorld world(false);
  TruthSurface t = wall_truth(-0.2, 0.2, -2.0, 0.0);
  const std::size_t wall_samples = t.samples.size();
  for (double y = 3.5; y < 9.5; y += 0.05) {
    t.samples.push_back({{0.0, y, -0.05}, {0, 0, -1}, 0.0025, Material::rock});
  }
  SurfaceVisibility v(world, t);
  v.add_ping(beam_at_bearing(0.0, {0.0, 0.0, -1.0}));
  for (std::size_t i = wall_samples; i < t.samples.size(); ++i) {
    EXPECT_EQ(v.flags()[i], 0) << t.samples[i].point.y;
  }
  EXPECT_EQ(flag_at(t, v, {0, 10, -0.5}), kVisibleInFan) << "the wall 2.9° up is seen";
}

TEST(Visibility, ADegenerateBeamSeesNothing) {
  const WallWorld world(false);
  const TruthSurface t = wall_truth(-1.0, 1.0, -10.0, 0.0);
  SurfaceVisibility v(world, t);
  v.add_ping({kHead, {0, 1, 0}, {0, 1, 0}});  // the plane's normal along the beam
  EXPECT_EQ(v.casts(), 0u);
  EXPECT_EQ(v.area_m2(kVisibleInFan), 0.0);
}

TEST(Visibility, ASurveysSetsLieWithinItsReach) {
  auto pool = std::make_shared<const PoolWorld>();
  PoolSurveyOptions o;
  o.horizontal_stations = 1;
  o.vertical_stations = 0;
  o.motion.scan_s = 16.0;
  auto survey = std::make_shared<const Survey>(pool_survey(*pool, o));
  const TruthSurface truth = truth_of(*pool, 0.25);
  const VisibilityOptions opts{.max_range_m = 20.0, .fan = false};
  const auto flags = survey_visibility(pool, survey, truth, opts);
  ASSERT_TRUE(flags);
  ASSERT_EQ(flags->size(), truth.samples.size());
  // Every sample seen lies within the maximum range (and the mark radius) of a head position
  // the survey passed through.
  std::vector<Vec3> heads;
  for (double s = 0.0; s < survey->duration_s(); s += 0.5)
    heads.push_back(survey->head_at(s).origin);
  std::size_t seen = 0;
  for (std::size_t i = 0; i < flags->size(); ++i) {
    if ((*flags)[i] == 0) continue;
    ++seen;
    double nearest = 1e300;
    for (const Vec3& h : heads)
      nearest = std::min(nearest, cavemap::mapping::norm(truth.samples[i].point - h));
    EXPECT_LE(nearest, 20.0 + 0.1 + 0.2) << i;
  }
  EXPECT_GT(seen, 0u);
  // A cancelled measure gives nothing.
  std::atomic<bool> cancel{true};
  EXPECT_FALSE(survey_visibility(pool, survey, truth, opts, &cancel));
}

}  // namespace
