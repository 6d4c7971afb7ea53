// Survey trajectories: the thesis's station layouts, continuity, staying in the water, and the
// boat, GPS and tether models.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <map>

#include "cavemap/sim/world/cave_world.hpp"
#include "cavemap/sim/world/pool_world.hpp"
#include "cavemap/sim/world/survey.hpp"
#include "cavemap/sim/world/survey_devices.hpp"
#include "cavemap/sim/world/survey_run.hpp"

#include "cavemap/mapping/localise/localise_config.hpp"
#include "cavemap/protocol/common/config_reader.hpp"

#include <GeographicLib/LocalCartesian.hpp>
#include <memory>

namespace {

using namespace cavemap::sim::world;
using cavemap::protocol::SonarOrientation;
using cavemap::sim::BoatState;
using cavemap::sim::RovOffset;

std::map<std::string, std::vector<const Station*>> by_set(const Survey& s) {
  std::map<std::string, std::vector<const Station*>> sets;
  for (const Station& st : s.stations()) sets[st.set].push_back(&st);
  return sets;
}

double horizontal(Vec3 a, Vec3 b) {
  return std::hypot(a.x - b.x, a.y - b.y);
}

// Walks the whole survey in small steps: speeds and turn rates within the motion's peaks,
// always in the water, the mounting changed only at the surface.
void expect_continuous_and_wet(const Survey& s, const World& w) {
  const SurveyMotion& m = s.motion();
  const double dt = 0.05;
  const double max_speed = std::hypot(m.transit_speed_mps, m.vertical_speed_mps) +
                           m.hover_wobble_m * 1.5;  // the wobble's own speed, fading in
  const double max_turn = m.turn_rate_dps + m.hover_wobble_deg * 1.5;
  SurveyState prev = s.at(0.0);
  for (double t = dt; t <= s.duration_s(); t += dt) {
    const SurveyState now = s.at(t);
    ASSERT_LE(cavemap::mapping::norm(now.rov.position - prev.rov.position), max_speed * dt)
        << "jump at t=" << t << " (" << to_string(now.phase) << ")";
    const double turn = std::abs(std::remainder(now.rov.heading_deg - prev.rov.heading_deg, 360.0));
    ASSERT_LE(turn, max_turn * dt) << "turn at t=" << t;
    // Landed, a block may stand close beside it; otherwise it keeps clear.
    const bool on_bottom = now.landed || now.phase == SurveyPhase::land;
    ASSERT_GT(w.water_distance(now.rov.position), on_bottom ? 0.0 : 0.05)
        << "out of the water at t=" << t << " (" << to_string(now.phase) << ")";
    ASSERT_NEAR(now.depth_m, -now.rov.position.z, 1e-12);
    if (now.mounting.orientation != prev.mounting.orientation) {
      ASSERT_LT(now.depth_m, 0.5) << "remounted under water at t=" << t;
    }
    prev = now;
  }
}

TEST(PoolSurvey, EightHorizontalAndSevenVerticalScansTwoPointSevenMetresApart) {
  const PoolWorld pool;
  const Survey s = pool_survey(pool);
  const auto sets = by_set(s);
  ASSERT_EQ(sets.at("horizontal").size(), 8u);
  ASSERT_EQ(sets.at("vertical").size(), 7u);
  for (const auto& [name, stations] : sets) {
    for (std::size_t i = 0; i < stations.size(); ++i) {
      const Station& st = *stations[i];
      EXPECT_TRUE(st.landed);  // "with the ROV stationary on the bottom"
      EXPECT_NEAR(st.position.z, pool.floor_z(st.position.y) + s.motion().rov_height_m, 1e-9);
      EXPECT_NEAR(st.heading_deg, 90.0, 1e-9);
      EXPECT_EQ(st.mounting.orientation, name == "horizontal"
                                             ? SonarOrientation::horizontal
                                             : SonarOrientation::vertical_athwartships);
      EXPECT_NEAR(st.scan_end_s - st.scan_start_s, s.motion().scan_s, 1e-9);
      if (i > 0) {
        EXPECT_NEAR(horizontal(st.position, stations[i - 1]->position), 2.7, 1e-9);
      }
    }
  }
  // Scanning means still: a landed ROV does not move at all.
  for (const Station& st : s.stations()) {
    for (double t = st.scan_start_s; t < st.scan_end_s; t += 1.0) {
      const SurveyState now = s.at(t);
      EXPECT_TRUE(now.scanning);
      EXPECT_TRUE(now.landed);
      EXPECT_EQ(now.station, st.index);
      EXPECT_EQ(now.rov.position, st.position);
    }
  }
}

TEST(PoolSurvey, IsContinuousAndStaysInTheWater) {
  const PoolWorld pool;
  const Survey s = pool_survey(pool);
  expect_continuous_and_wet(s, pool);
  // The base stands on the deck: no drift, no dropouts.
  EXPECT_EQ(s.at(0.0).boat, s.at(s.duration_s()).boat);
  EXPECT_TRUE(s.gps_dropouts().empty());
}

TEST(CaveSurvey, FourSetsAfterTheThesis) {
  const CaveWorld cave;
  const Survey s = cave_survey(cave);
  const auto sets = by_set(s);
  ASSERT_EQ(sets.size(), 4u);
  EXPECT_EQ(sets.at("horizontal-landed").size(), 7u);
  EXPECT_EQ(sets.at("horizontal-hover").size(), 7u);
  EXPECT_EQ(sets.at("vertical-1").size(), 14u);
  EXPECT_GE(sets.at("vertical-2").size(), 13u);
  for (const Station* st : sets.at("horizontal-landed")) {
    EXPECT_TRUE(st->landed);
    EXPECT_EQ(st->mounting.orientation, SonarOrientation::horizontal);
    // On whatever lies below it, rubble included: resting on the highest point under it.
    const auto below = cave.cast(st->position, {0, 0, -1}, 5.0);
    ASSERT_TRUE(below);
    EXPECT_GE(below->range_m, s.motion().rov_height_m - 0.01);
    EXPECT_LT(below->range_m, s.motion().rov_height_m + 0.6);
  }
  for (const Station* st : sets.at("horizontal-hover")) {
    EXPECT_FALSE(st->landed);
    EXPECT_GE(-st->position.z, 5.0);  // "hovering at a depth of between 5 and 10 meters"
    EXPECT_LE(-st->position.z, 10.0);
  }
  for (const char* set : {"vertical-1", "vertical-2"}) {
    for (const Station* st : sets.at(set)) {
      EXPECT_EQ(st->mounting.orientation, SonarOrientation::vertical_athwartships);
      // "facing approximately along the length of the cave"
      const CaveStation where = cave.locate(st->position);
      EXPECT_NEAR(std::remainder(st->heading_deg - where.heading_deg, 360.0), 0.0, 1e-6);
      EXPECT_NEAR(where.u_m, 0.0, 1e-6);
    }
  }
  // "at a variety of depths"
  double lo = 1e9, hi = -1e9;
  for (const Station* st : sets.at("vertical-2")) {
    lo = std::min(lo, -st->position.z);
    hi = std::max(hi, -st->position.z);
  }
  EXPECT_GT(hi - lo, 3.0);
  // Hovering is not still (the thesis assumed it was; cavemap must not need that).
  const Station& hover = *sets.at("horizontal-hover").front();
  const double mid = (hover.scan_start_s + hover.scan_end_s) / 2.0;
  EXPECT_GT(cavemap::mapping::norm(s.at(mid).rov.position - s.at(mid + 3.0).rov.position), 0.01);
}

TEST(CaveSurvey, IsContinuousAndStaysInTheWater) {
  const CaveWorld cave;
  expect_continuous_and_wet(cave_survey(cave), cave);
}

TEST(CaveSurvey, TheBoatDriftsTheGpsDropsOutAndTheTetherErrorGrows) {
  const CaveWorld cave;
  const Survey s = cave_survey(cave);
  // Drift: a wander of about boat_drift_m around the anchor, smooth.
  double spread = 0.0;
  const Vec3 b0 = s.boat_at(0.0);
  for (double t = 0.0; t < s.duration_s(); t += 10.0) {
    spread = std::max(spread, horizontal(s.boat_at(t), b0));
    EXPECT_LT(horizontal(s.boat_at(t + 1.0), s.boat_at(t)), 0.5);
    EXPECT_EQ(s.boat_at(t).z, 0.0);
  }
  EXPECT_GT(spread, 2.0);
  EXPECT_LT(spread, 4.0 * s.motion().boat_drift_m);
  // Dropouts: several over an hour-long survey, and the state says so.
  ASSERT_GE(s.gps_dropouts().size(), 3u);
  for (const TimeWindow& w : s.gps_dropouts()) {
    EXPECT_FALSE(s.at((w.start_s + w.end_s) / 2.0).gps_valid);
    EXPECT_LT(w.start_s, w.end_s);
  }
  EXPECT_TRUE(s.at(0.0).gps_valid || s.gps_dropouts().front().start_s == 0.0);
  // The tether: sigma grows past the sensored length with what is paid out.
  const Station& mouth = s.stations().front();
  const Station& deep = s.stations()[6];  // the last landed station, 54 m in
  const SurveyState a = s.at(mouth.scan_start_s), b = s.at(deep.scan_start_s);
  EXPECT_GT(b.tether_length_m, a.tether_length_m + 30.0);
  EXPECT_GT(b.tether_sigma_m, a.tether_sigma_m + 1.0);
  const SurveyMotion& m = s.motion();
  EXPECT_NEAR(b.tether_sigma_m,
              m.tether_sigma_m + m.tether_growth * (b.tether_length_m - m.tether_sensored_m), 1e-9);
  EXPECT_NEAR(b.tether_length_m, m.tether_slack * cavemap::mapping::norm(b.rov.position - b.boat),
              1e-9);
  // The error is about sigma in size, and smooth.
  double sum2 = 0.0;
  int n = 0;
  for (double t = 0.0; t < s.duration_s(); t += 5.0, ++n) {
    const SurveyState st = s.at(t);
    const Vec3 e = st.tether_error * (1.0 / st.tether_sigma_m);
    sum2 += cavemap::mapping::dot(e, e) / 3.0;
  }
  EXPECT_NEAR(sum2 / n, 1.0, 0.35);
}

TEST(Survey, IsFixedByItsSeed) {
  const CaveWorld cave;
  CaveSurveyOptions a, b;
  b.motion.seed = 2;
  const Survey sa = cave_survey(cave, a), sa2 = cave_survey(cave, a), sb = cave_survey(cave, b);
  for (double t : {0.0, 100.0, 1000.0, 2000.0}) {
    EXPECT_EQ(sa.at(t).rov.position, sa2.at(t).rov.position);
    EXPECT_EQ(sa.at(t).boat, sa2.at(t).boat);
    EXPECT_NE(sa.at(t).boat, sb.at(t).boat);
  }
}

TEST(Survey, TimeIsClampedAndTheEndsAreAtTheSurface) {
  const PoolWorld pool;
  const Survey s = pool_survey(pool);
  EXPECT_EQ(s.at(-5.0).rov.position, s.at(0.0).rov.position);
  EXPECT_EQ(s.at(1e9).rov.position, s.at(s.duration_s()).rov.position);
  EXPECT_EQ(s.at(0.0).phase, SurveyPhase::surface);
  EXPECT_EQ(s.at(s.duration_s()).phase, SurveyPhase::surface);
  EXPECT_LT(s.at(0.0).depth_m, 0.5);
}

TEST(Survey, NamedSurveys) {
  const PoolWorld pool;
  const CaveWorld cave;
  EXPECT_EQ(survey_names(pool).front(), "full");
  EXPECT_EQ(named_survey(pool, "full")->stations().size(), 15u);
  EXPECT_EQ(named_survey(pool, "horizontal")->stations().size(), 8u);
  EXPECT_EQ(named_survey(pool, "vertical")->stations().size(), 7u);
  const auto pool_short = named_survey(pool, "short");
  ASSERT_TRUE(pool_short);
  EXPECT_EQ(pool_short->stations().size(), 4u);
  EXPECT_LT(pool_short->duration_s(), 600.0);
  EXPECT_FALSE(named_survey(pool, "landed"));
  EXPECT_EQ(named_survey(cave, "landed")->stations().size(), 7u);
  const auto cave_short = named_survey(cave, "short");
  ASSERT_TRUE(cave_short);
  EXPECT_EQ(cave_short->stations().size(), 7u);
  expect_continuous_and_wet(*cave_short, cave);
  expect_continuous_and_wet(*named_survey(cave, "vertical"), cave);
  EXPECT_FALSE(named_survey(cave, "nope"));
}

// The GPS and tether simulators' view of a survey: the boat in WGS84, the ROV from the boat.
TEST(SurveyDevices, TheBoatOnEarthAndTheRovFromTheBoat) {
  const CaveWorld cave;
  auto s = std::make_shared<const Survey>(cave_survey(cave));
  const GeoPoint a = cave.anchor();
  const auto boat = boat_trajectory(s, a);
  const auto rov = rov_trajectory(s);
  const GeographicLib::LocalCartesian frame(a.lat_deg, a.lon_deg, a.height_m);
  for (double t : {0.0, 500.0, 1234.5, 3000.0}) {
    const BoatState b = boat(t);
    double x = 0, y = 0, z = 0;
    frame.Forward(b.lat_deg, b.lon_deg, b.alt_msl_m, x, y, z);
    const Vec3 want = s->boat_at(t);
    EXPECT_NEAR(x, want.x, 1e-6);
    EXPECT_NEAR(y, want.y, 1e-6);
    EXPECT_NEAR(z, 0.0, 1e-6);
    EXPECT_DOUBLE_EQ(b.heading_deg, s->boat_heading_at(t));
    EXPECT_LT(b.speed_mps, 1.0);  // drifting, not steaming
    const RovOffset o = rov(t);
    const SurveyState st = s->at(t);
    EXPECT_NEAR(o.north_m, st.rov.position.y - want.y, 1e-9);
    EXPECT_NEAR(o.east_m, st.rov.position.x - want.x, 1e-9);
    EXPECT_NEAR(o.down_m, st.depth_m, 1e-9);
  }
}

// At n times real time the estimator's errors change n times faster in the daemon's clock, so
// the generated configuration divides the localisation's correlation times by n (and parses).
TEST(GeneratedDaemonConfig, DividesTheLocalisationsTimeConstantsByTheSpeed) {
  namespace sw = cavemap::sim::world;
  namespace loc = cavemap::mapping::localise;
  auto world = sw::make_world("pool", 1);
  ASSERT_TRUE(world) << world.error();
  auto survey = sw::make_survey(**world, "short", 1);
  ASSERT_TRUE(survey) << survey.error();
  const auto mounting = sw::mounting_spans(**survey).front().mounting;
  const auto parsed = [&](double speed) {
    sw::SurveyRunOptions o;
    o.speed = speed;
    nlohmann::json c = sw::daemon_config(o, **world, mounting);
    cavemap::protocol::ConfigNode node(c.at("localise"), "localise");
    return loc::parse_localise_config(node);
  };
  const loc::LocaliseConfig defaults;
  EXPECT_EQ(parsed(1.0), defaults);
  const loc::LocaliseConfig fast = parsed(6.0);
  EXPECT_DOUBLE_EQ(fast.horizontal_tau_s, defaults.horizontal_tau_s / 6.0);
  EXPECT_DOUBLE_EQ(fast.vertical_tau_s, defaults.vertical_tau_s / 6.0);
  EXPECT_DOUBLE_EQ(fast.heading_tau_s, defaults.heading_tau_s / 6.0);
  EXPECT_DOUBLE_EQ(fast.scan_match.max_gap_s, defaults.scan_match.max_gap_s / 6.0);
  EXPECT_FALSE(fast.live.enabled);
  EXPECT_EQ(fast.method, defaults.method);
}

}  // namespace
