// The head's pose on the ROV, a world seen through a moving head (the simulated SeaNet head's
// scene), and a full sweep in the pool showing the pool.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <memory>
#include <numbers>

#include "cavemap/sim/world/pool_world.hpp"
#include "cavemap/sim/world/random.hpp"
#include "cavemap/sim/world/survey.hpp"
#include "cavemap/sim/world/world_sonar.hpp"
#include "world_test_checks.hpp"

namespace {

using namespace cavemap::sim::world;
using namespace cavemap::test::world;
using cavemap::protocol::SonarMounting;
using cavemap::protocol::SonarOrientation;
constexpr double kPi = std::numbers::pi;

TEST(HeadPose, MountingsPointWhereTheConventionsSay) {
  BodyPose rov{{10.0, 20.0, -5.0}, 90.0, 0.0, 0.0};  // facing east
  SonarMounting m;
  m.offset_forward_m = 0.1;
  m.offset_down_m = -0.15;
  HeadFrame h = head_frame(rov, m);
  expect_near(h.origin, {10.1, 20.0, -4.85});
  expect_near(h.ahead, {1, 0, 0});   // forward
  expect_near(h.right, {0, -1, 0});  // starboard of an east-facing ROV: south
  Beam b = beam_at(h, kPi / 2.0);
  expect_near(b.direction, {0, -1, 0});
  expect_near(b.plane_normal, {0, 0, -1});  // ahead x right: the bearing turns clockwise

  m.orientation = SonarOrientation::vertical_athwartships;
  h = head_frame(rov, m);
  expect_near(h.ahead, {0, 0, 1});
  expect_near(h.right, {0, -1, 0});
  expect_near(beam_at(h, 0.0).plane_normal, {1, 0, 0});  // a cross-section across the ROV

  m.orientation = SonarOrientation::vertical_fore_aft;
  h = head_frame(rov, m);
  expect_near(h.right, {1, 0, 0});

  m.orientation = SonarOrientation::horizontal;
  m.inverted = true;
  h = head_frame(rov, m);
  expect_near(h.right, {0, 1, 0});
  m.inverted = false;
  m.bearing_offset_deg = 90.0;  // bearing 3200 now points where 4800 did
  h = head_frame(rov, m);
  expect_near(h.ahead, {0, -1, 0}, 1e-12);
}

TEST(HeadPose, PitchAndRollTurnTheBody) {
  // Nose up 90 degrees: forward is up. Roll 90 degrees starboard down: starboard is down.
  expect_near(body_to_local({1, 0, 0}, 0.0, 90.0, 0.0), {0, 0, 1}, 1e-12);
  expect_near(body_to_local({0, 1, 0}, 0.0, 0.0, 90.0), {0, 0, -1}, 1e-12);
  expect_near(body_to_local({1, 0, 0}, 0.0, 0.0, 0.0), {0, 1, 0}, 1e-12);  // north
}

TEST(WorldSonarView, RendersTheWorldFromThePoseAtThePingsTime) {
  auto pool = std::make_shared<const PoolWorld>();
  const HeadFrame fixed{{12.5, 40.0, -3.0}, {0, 1, 0}, {1, 0, 0}};
  int asked = 0;
  const WorldSonarView view(pool, EchoModel{}, [&](std::int64_t) {
    ++asked;
    return fixed;
  });
  std::vector<std::uint8_t> a(794), b(794);
  view.render(0.0, 3200, 0.0638, 123, 5, a);
  EchoModel{}.render(*pool, beam_at(fixed, 0.0), {794, 0.0638, hash_combine(5, 3200)}, b);
  EXPECT_EQ(a, b);
  EXPECT_EQ(asked, 1);
  view.render(0.0, 3200, 0.0638, 123, 5, b);
  EXPECT_EQ(a, b);  // a replayed ping is the same ping
}

TEST(WorldSonarView, FollowsASurveyAtItsSpeed) {
  auto pool = std::make_shared<const PoolWorld>();
  auto survey = std::make_shared<const Survey>(pool_survey(*pool));
  const std::int64_t start = 1'000'000'000;
  const auto source = survey_head_pose(survey, start, 4.0);
  const double t = survey->stations()[2].scan_start_s;
  const HeadFrame h = source(start + static_cast<std::int64_t>(t / 4.0 * 1e9));
  const HeadFrame want = survey->head_at(t);
  expect_near(h.origin, want.origin, 1e-6);
  expect_near(h.ahead, want.ahead, 1e-9);
}

// A full turn of a horizontal head at the fourth pool station: wherever the beam's axis meets
// a wall beyond the near field and not at grazing incidence, the brightest echo past the near
// field is that wall (not the floor, nor a ghost).
TEST(WorldSonarView, AHorizontalSweepShowsThePool) {
  auto pool = std::make_shared<const PoolWorld>();
  auto survey = std::make_shared<const Survey>(pool_survey(*pool));
  const Station& st = survey->stations()[3];
  const double t = st.scan_start_s;
  const WorldSonarView view(pool, EchoModel{}, [&](std::int64_t) { return survey->head_at(t); });
  const HeadFrame head = survey->head_at(t);
  int agree = 0, total = 0;
  for (int bearing = 0; bearing < 6400; bearing += 64) {
    const double angle = (bearing - 3200) * 2.0 * kPi / 6400.0;
    std::vector<std::uint8_t> bins(794);
    view.render(angle, static_cast<std::uint16_t>(bearing), 0.0638, 0,
                static_cast<std::uint64_t>(bearing), bins);
    const Beam beam = beam_at(head, angle);
    const auto wall = pool->cast(beam.origin, beam.direction, 50.0);
    if (!wall || wall->range_m < 4.5) continue;
    const double incidence = std::acos(-cavemap::mapping::dot(beam.direction, wall->normal));
    if (incidence > 60.0 * kPi / 180.0) continue;
    ++total;
    const std::size_t from = static_cast<std::size_t>(4.0 / 0.0638);  // past the near field
    const auto peak = std::max_element(bins.begin() + static_cast<long>(from), bins.end());
    const double r = (static_cast<double>(peak - bins.begin()) + 0.5) * 0.0638;
    if (std::abs(r - wall->range_m) < 0.5) ++agree;
  }
  EXPECT_GT(total, 40);
  EXPECT_GE(agree, total * 9 / 10) << agree << " of " << total;
}

TEST(WorldScene, IsTheSimulatedHeadsScene) {
  auto pool = std::make_shared<const PoolWorld>();
  const HeadFrame fixed{{12.5, 40.0, -3.0}, {0, 1, 0}, {1, 0, 0}};
  WorldScene scene(WorldSonarView(pool, EchoModel{}, [&](std::int64_t) { return fixed; }));
  cavemap::sim::SonarScene& as_scene = scene;
  cavemap::sim::SceneRequest r;
  r.bearing = 3200;
  r.angle_rad = 0.0;
  r.bins = 794;
  r.bin_length_m = 0.0638;
  r.ping_index = 9;
  std::vector<std::uint8_t> a(794), b(794);
  as_scene.render(r, a);
  scene.view().render(0.0, 3200, 0.0638, 0, 9, b);
  EXPECT_EQ(a, b);
  EXPECT_GT(*std::max_element(a.begin(), a.end()), 100);
}

}  // namespace
