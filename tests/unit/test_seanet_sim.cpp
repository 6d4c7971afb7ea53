// The simulated head's pure parts: the motor's sector turns against the bearings of the two
// real recordings (docs/protocols/seanet.md §9), and the pool scene.

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "cavemap/protocol/seanet/message.hpp"
#include "cavemap/sim/seanet_motor.hpp"
#include "pool_scene.hpp"

using namespace cavemap;
namespace seanet = protocol::seanet;

namespace {

seanet::HeadCommand sector(std::uint16_t left, std::uint16_t right, std::uint8_t step,
                           bool scan_right) {
  seanet::HeadCommand c;
  c.hd_ctrl = seanet::hd_ctrl::kAdc8On | (scan_right ? seanet::hd_ctrl::kScanRight : 0);
  c.left_limit = left;
  c.right_limit = right;
  c.step = step;
  return c;
}

std::vector<sim::MotorStep> run(sim::SeanetMotor& m, int n) {
  std::vector<sim::MotorStep> out;
  for (int i = 0; i < n; ++i) out.push_back(m.next());
  return out;
}

}  // namespace

TEST(SeanetMotor, DstClampsReportsTheSweepCodeAndStepsBackAlongTheGrid) {
  // The 2017 DST: step 32, LeftLim 1778, RightLim 4622; its grid holds 1806 and 4622.
  sim::SeanetMotor m(sim::SectorTurn::dst);
  m.configure(sector(1778, 4622, 32, true), 4558);
  const auto s = run(m, 6);
  EXPECT_EQ(s[0].bearing, 4558);  // the first ping is where the transducer points
  EXPECT_EQ(s[1].bearing, 4590);
  EXPECT_EQ(s[2].bearing, 4622);  // exactly RightLim:
  EXPECT_EQ(s[2].sweep_code, seanet::sweep_code::kRightLimit);
  EXPECT_FALSE(s[2].scan_right);  // scanright already cleared in this reply (0x2389)
  EXPECT_EQ(s[3].bearing, 4590);
  EXPECT_EQ(s[3].sweep_code, 0);
  EXPECT_EQ(s[4].bearing, 4558);

  m.configure(sector(1778, 4622, 32, false), 1870);
  const auto l = run(m, 6);
  EXPECT_EQ(l[0].bearing, 1870);
  EXPECT_EQ(l[1].bearing, 1838);
  EXPECT_EQ(l[2].bearing, 1806);
  EXPECT_EQ(l[3].bearing, 1778);  // a 28-unit partial step onto LeftLim
  EXPECT_EQ(l[3].sweep_code, seanet::sweep_code::kLeftLimit);
  EXPECT_TRUE(l[3].scan_right);   // back to 0x238D
  EXPECT_EQ(l[4].bearing, 1806);  // then the previous grid again
  EXPECT_EQ(l[4].sweep_code, 0);
  EXPECT_EQ(l[5].bearing, 1838);
}

TEST(SeanetMotor, Dst2017SweepCoversTheSectorBackAndForth) {
  sim::SeanetMotor m(sim::SectorTurn::dst);
  m.configure(sector(1778, 4622, 32, true), 3118);  // the capture's first bearing
  int rights = 0, lefts = 0;
  for (const auto& s : run(m, 400)) {
    EXPECT_GE(s.bearing, 1778);
    EXPECT_LE(s.bearing, 4622);
    rights += s.sweep_code == seanet::sweep_code::kRightLimit;
    lefts += s.sweep_code == seanet::sweep_code::kLeftLimit;
  }
  // 2844 units at 32 per ping: a sweep is about 89 pings; 400 pings turn 4 or 5 times.
  EXPECT_GE(rights + lefts, 4);
  EXPECT_LE(std::abs(rights - lefts), 1);
}

TEST(SeanetMotor, SeaKing2005RepeatsTheTurnBearingWithTheDirectionToggled) {
  // Step 64, LeftLim 2400, RightLim 4000, grid 3200 + k * 64; sweep code always 0.
  sim::SeanetMotor m(sim::SectorTurn::repeat_2005);
  m.configure(sector(2400, 4000, 64, true), 3840);
  const auto r = run(m, 5);
  std::vector<std::uint16_t> bearings;
  for (const auto& s : r) bearings.push_back(s.bearing);
  EXPECT_EQ(bearings, (std::vector<std::uint16_t>{3840, 3904, 3968, 3968, 3904}));
  EXPECT_TRUE(r[2].scan_right);
  EXPECT_FALSE(r[3].scan_right);  // the repeat carries the toggled direction
  for (const auto& s : r) EXPECT_EQ(s.sweep_code, 0);

  m.configure(sector(2400, 4000, 64, false), 2496);
  bearings.clear();
  for (const auto& s : run(m, 5)) bearings.push_back(s.bearing);
  // One grid point past LeftLim (2368, 32 beyond 2400), twice.
  EXPECT_EQ(bearings, (std::vector<std::uint16_t>{2496, 2432, 2368, 2368, 2432}));
}

TEST(SeanetMotor, ContinuousStareReverseAndASectorAcrossAstern) {
  sim::SeanetMotor m;
  seanet::HeadCommand c;
  c.hd_ctrl = seanet::hd_ctrl::kCont | seanet::hd_ctrl::kScanRight;
  c.step = 16;
  m.configure(c, 6390);
  EXPECT_EQ(m.next().bearing, 6390);
  EXPECT_EQ(m.next().bearing, 6);  // wraps through 0
  m.reverse();
  EXPECT_EQ(m.next().bearing, 6390);

  c.hd_ctrl = seanet::hd_ctrl::kStareLLim;
  c.left_limit = 1234;
  m.configure(c, 3200);
  for (const auto& s : run(m, 3)) EXPECT_EQ(s.bearing, 1234);

  // LeftLim 6000, RightLim 400: a sector across astern (it wraps, §6).
  sim::SeanetMotor w(sim::SectorTurn::dst);
  w.configure(sector(6000, 400, 100, true), 6300);
  std::vector<std::uint16_t> b;
  for (const auto& s : run(w, 8)) b.push_back(s.bearing);
  EXPECT_EQ(b, (std::vector<std::uint16_t>{6300, 0, 100, 200, 300, 400, 300, 200}));
  // A start outside the sector begins at the limit it scans away from.
  w.configure(sector(6000, 400, 100, true), 3200);
  EXPECT_EQ(w.next().bearing, 6000);
}

TEST(PoolScene, WallDistanceAndTheEchoAtIt) {
  test::PoolScene::Options o;
  o.head_x_m = 0.0;
  o.head_y_m = 0.0;
  o.radius_m = 5.0;
  test::PoolScene centre(o);
  EXPECT_NEAR(centre.wall_distance(0.3), 5.0, 1e-12);
  test::PoolScene scene;  // head at (1, -0.5)
  EXPECT_NEAR(scene.wall_distance(0.0), std::sqrt(25.0 - 0.25) - 1.0, 1e-12);
  EXPECT_NEAR(scene.wall_distance(std::numbers::pi), std::sqrt(25.0 - 0.25) + 1.0, 1e-12);

  sim::SceneRequest r;
  r.bins = 200;
  r.bin_length_m = 0.05;
  std::vector<std::uint8_t> bins(r.bins);
  scene.render(r, bins);
  const auto peak = std::max_element(bins.begin() + 40, bins.end()) - bins.begin();
  // The strongest return beyond the near field is at the wall.
  EXPECT_NEAR((static_cast<double>(peak) + 0.5) * r.bin_length_m, scene.wall_distance(0.0), 0.1);
  EXPECT_GT(bins[static_cast<std::size_t>(peak)], 150);
  // Near-field noise is strong, the water in between quiet, the shadow behind the wall quieter.
  EXPECT_GT(bins[0], 60);
  EXPECT_LT(bins[50], 40);
  EXPECT_LT(bins[199], 15);
}

TEST(PoolScene, DeterministicForASeedAndDifferentAcrossSeeds) {
  sim::SceneRequest r;
  r.bins = 100;
  r.bin_length_m = 0.06;
  r.bearing = 3300;
  r.angle_rad = 100 * 2 * std::numbers::pi / 6400;
  r.ping_index = 42;
  std::vector<std::uint8_t> a(100), b(100), c(100);
  test::PoolScene one;
  test::PoolScene again;
  test::PoolScene::Options other;
  other.seed = 2;
  test::PoolScene two(other);
  one.render(r, a);
  again.render(r, b);
  two.render(r, c);
  EXPECT_EQ(a, b);
  EXPECT_NE(a, c);
  r.ping_index = 43;  // the next ping at the same bearing has fresh noise
  one.render(r, b);
  EXPECT_NE(a, b);
}
