// The pose estimator on synthetic inputs: exact interpolation, headings through north, GPS
// loss and return, every tether mode and frame, declination, sigma, and every rejection path.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "cavemap/mapping/pose/angles.hpp"
#include "cavemap/mapping/pose/pose_estimator.hpp"
#include "pose_test_records.hpp"

using namespace cavemap;
using namespace cavemap::mapping::pose;
using namespace cavemap::test::pose;
using Kind = IngestOutcome::Kind;

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

constexpr double kLat0 = 36.0455;  // Gozo, where the thesis's sea cave is
constexpr double kLon0 = 14.1945;
constexpr double kGeoid = 38.4;

// A boat fix `east`, `north` metres from the anchor point.
protocol::GnssFix boat_at(std::int64_t t, double east, double north) {
  const Geo g = offset_geo(kLat0, kLon0, kGeoid, east, north);
  return fix(t, g.lat, g.lon, kGeoid);
}

double t_s(std::int64_t t) {
  return static_cast<double>(t) * 1e-9;
}

// Feeds the ROV and tether a steady state so that only the part under test varies.
void steady_rov(PoseEstimator& est, std::int64_t from, std::int64_t to, std::int64_t step) {
  for (std::int64_t t = from; t <= to; t += step) {
    ASSERT_EQ(est.ingest("rov", rov(t, 10.0, 45.0)).kind, Kind::accepted);
  }
}

}  // namespace

// Boat drifting in a straight line (GPS 1 Hz), turning through north (HDT 10 Hz) with a
// lever arm; the tether offset growing linearly (5 Hz); the ROV diving and turning through
// north (8 Hz). At any time in between, the state is the trajectory itself.
TEST(PoseEstimator, InterpolationIsExactOnASyntheticTrajectory) {
  PoseConfig config;
  config.anchor = GeoAnchor{kLat0, kLon0, kGeoid, true, "config", 0};
  config.boat.lever_arm_forward_m = 1.5;
  config.boat.lever_arm_starboard_m = -0.5;
  PoseEstimator est(config);
  const auto boat = [](double s) { return std::pair{1.0 + 0.3 * s, -2.0 + 0.1 * s}; };
  const auto boat_heading = [](double s) { return wrap_360(350.0 + 2.0 * s); };
  const auto off = [](double s) { return std::pair{10.0 + 0.5 * s, -3.0 + 0.2 * s}; };
  const auto depth = [](double s) { return 5.0 + 0.25 * s; };
  const auto heading = [](double s) { return wrap_360(300.0 + 7.0 * s); };

  // Interleave the four sources in time order, as the bus would.
  const std::int64_t end = 20 * kSecond;
  std::int64_t next_gps = 50 * kMs, next_hdt = 0, next_tether = 20 * kMs, next_rov = 10 * kMs;
  while (true) {
    const std::int64_t t = std::min({next_gps, next_hdt, next_tether, next_rov});
    if (t > end) break;
    if (t == next_gps) {
      const auto [e, n] = boat(t_s(t));
      ASSERT_EQ(est.ingest("gps", boat_at(t, e, n)).kind, Kind::accepted) << t;
      next_gps += kSecond;
    }
    if (t == next_hdt) {
      ASSERT_EQ(est.ingest("gps", hdt(t, boat_heading(t_s(t)))).kind, Kind::accepted);
      next_hdt += 100 * kMs;
    }
    if (t == next_tether) {
      const auto [n, e] = off(t_s(t));
      ASSERT_EQ(est.ingest("tether", offset(t, n, e, 7.0, 'T')).kind, Kind::accepted);
      next_tether += 200 * kMs;
    }
    if (t == next_rov) {
      ASSERT_EQ(est.ingest("rov", rov(t, depth(t_s(t)), heading(t_s(t)))).kind, Kind::accepted);
      next_rov += 125 * kMs;
    }
  }
  EXPECT_EQ(est.tether_mode(), TetherMode::relative);

  for (std::int64_t t = kSecond; t < 19 * kSecond; t += 123'456'789) {
    const double s = t_s(t);
    const auto state = est.state_at(t);
    ASSERT_TRUE(state) << s << ": " << to_string(state.error());
    const auto [be, bn] = boat(s);
    const double psi = deg_to_rad(boat_heading(s));
    const double arm_e = 1.5 * std::sin(psi) + -0.5 * std::cos(psi);
    const double arm_n = 1.5 * std::cos(psi) - -0.5 * std::sin(psi);
    const auto [on, oe] = off(s);
    EXPECT_NEAR(state->boat_antenna.x, be, 1e-6) << s;
    EXPECT_NEAR(state->boat_antenna.y, bn, 1e-6) << s;
    EXPECT_NEAR(state->position.x, be + arm_e + oe, 1e-6) << s;
    EXPECT_NEAR(state->position.y, bn + arm_n + on, 1e-6) << s;
    EXPECT_NEAR(state->position.z, -depth(s), 1e-9) << s;
    EXPECT_NEAR(heading_delta_deg(heading(s), state->heading_deg), 0.0, 1e-9) << s;
    EXPECT_NEAR(heading_delta_deg(boat_heading(s), state->boat_heading_deg), 0.0, 1e-9) << s;
    EXPECT_EQ(state->heading_source, HeadingSource::true_heading);
    EXPECT_EQ(state->boat_heading_source, HeadingSource::true_heading);
    EXPECT_FALSE(state->attitude_measured);
  }
}

TEST(PoseEstimator, RovHeadingWrapsThroughNorthTheShortWay) {
  PoseConfig config;
  config.anchor = GeoAnchor{kLat0, kLon0, kGeoid, true, "config", 0};
  config.tether.mode = TetherMode::absolute;
  PoseEstimator est(config);
  est.ingest("tether", fix(0, kLat0, kLon0));
  est.ingest("tether", fix(kSecond, kLat0, kLon0));
  est.ingest("rov", rov(0, 3.0, 350.0));
  est.ingest("rov", rov(kSecond, 3.0, 10.0));
  const auto mid = est.state_at(kSecond / 2);
  ASSERT_TRUE(mid);
  EXPECT_NEAR(heading_delta_deg(0.0, mid->heading_deg), 0.0, 1e-9);  // not 180
  const auto quarter = est.state_at(kSecond / 4);
  EXPECT_NEAR(quarter->heading_deg, 355.0, 1e-9);
}

TEST(PoseEstimator, GpsLossHoldsTheBoatAndGrowsSigmaUntilTheLimitThenReturns) {
  PoseConfig config;  // gps_sigma 2.5 m, drift 0.2 m/s, hold 120 s; tether sigma 1.5 m
  PoseEstimator est(config);
  for (std::int64_t s = 0; s <= 10; ++s)
    ASSERT_EQ(est.ingest("gps", boat_at(s * kSecond, 0, 0)).kind, Kind::accepted);
  for (std::int64_t t = 0; t <= 200 * kSecond; t += 200 * kMs) {
    ASSERT_EQ(est.ingest("tether", offset(t, 0.0, 0.0, 5.0)).kind, Kind::accepted);
  }
  steady_rov(est, 0, 200 * kSecond, 500 * kMs);

  const auto at_fix = est.state_at(10 * kSecond);
  ASSERT_TRUE(at_fix);
  EXPECT_NEAR(at_fix->sigma_horizontal_m, std::hypot(2.5, 1.5), 1e-9);

  // The fix is lost at 11 s: the GGAs keep coming, with no position.
  for (std::int64_t s = 11; s <= 60; ++s) {
    ASSERT_EQ(est.ingest("gps", no_fix(s * kSecond)).kind, Kind::no_fix);
  }
  EXPECT_EQ(est.counters(Source::gps).no_fix, 50u);
  const auto lost = est.state_at(30 * kSecond);
  ASSERT_TRUE(lost);
  EXPECT_NEAR(lost->boat_antenna.x, 0.0, 1e-9);  // held
  EXPECT_NEAR(lost->sigma_horizontal_m, std::hypot(2.5 + 0.2 * 20.0, 1.5), 1e-9);
  const auto later = est.state_at(50 * kSecond);
  EXPECT_GT(later->sigma_horizontal_m, lost->sigma_horizontal_m);
  EXPECT_FALSE(est.state_at(131 * kSecond));  // beyond boat.hold_max_s (120 s)
  EXPECT_EQ(est.state_at(131 * kSecond).error(), UnknownReason::no_boat_position);

  // Back at 61 s, the boat 5 m east (drifted at 0.1 m/s).
  for (std::int64_t s = 61; s <= 70; ++s) {
    ASSERT_EQ(est.ingest("gps", boat_at(s * kSecond, 5.0, 0.0)).kind, Kind::accepted);
  }
  const auto back = est.state_at(65 * kSecond);
  ASSERT_TRUE(back);
  EXPECT_NEAR(back->boat_antenna.x, 5.0, 1e-6);
  EXPECT_NEAR(back->sigma_horizontal_m, std::hypot(2.5, 1.5), 1e-9);
  // Read again afterwards, the outage is interpolated across (both ends within the hold).
  const auto across = est.state_at(35 * kSecond + kSecond / 2);
  ASSERT_TRUE(across);
  EXPECT_NEAR(across->boat_antenna.x, 2.5, 1e-6);
  // The tether, sampled at 35.4 and 35.6 s, adds its own 0.1 s of growth.
  EXPECT_NEAR(across->sigma_horizontal_m, std::hypot(2.5 + 0.2 * 25.5, 1.5 + 1.5 * 0.1), 1e-9);
}

TEST(PoseEstimator, AbsoluteTetherNeedsNoBoatAndSigmaGrowsWithDistanceFromTheBase) {
  PoseEstimator est({});  // tether.mode detect: a GGA on the tether means absolute
  EXPECT_TRUE(est.ray_needs(Source::gps));
  ASSERT_EQ(est.ingest("gps", boat_at(0, 0.0, 0.0)).kind, Kind::accepted);
  const Geo rov_geo = offset_geo(kLat0, kLon0, kGeoid, 30.0, 40.0);
  ASSERT_EQ(est.ingest("tether", fix(0, rov_geo.lat, rov_geo.lon, kGeoid)).kind, Kind::accepted);
  EXPECT_EQ(est.tether_mode(), TetherMode::absolute);
  EXPECT_FALSE(est.ray_needs(Source::gps));
  EXPECT_TRUE(est.ray_needs(Source::tether));
  EXPECT_TRUE(est.ray_needs(Source::rov));
  est.ingest("rov", rov(0, 12.0, 90.0));
  const auto s = est.state_at(0);
  ASSERT_TRUE(s);
  EXPECT_NEAR(s->position.x, 30.0, 1e-6);
  EXPECT_NEAR(s->position.y, 40.0, 1e-6);
  EXPECT_DOUBLE_EQ(s->position.z, -12.0);
  EXPECT_NEAR(s->tether_distance_m, 50.0, 1e-6);
  EXPECT_NEAR(s->sigma_horizontal_m, 1.5 + 0.05 * 50.0, 1e-6);
  EXPECT_NEAR(s->sigma_vertical_m, 0.1, 1e-12);
  EXPECT_NEAR(s->sigma_m(), std::hypot(4.0, 0.1), 1e-6);

  // Without any boat GPS, absolute fixes still place the ROV (the distance is then unknown).
  PoseEstimator lone({});
  lone.ingest("tether", fix(0, rov_geo.lat, rov_geo.lon, kGeoid));
  lone.ingest("rov", rov(0, 12.0, 90.0));
  const auto l = lone.state_at(0);
  ASSERT_TRUE(l);
  EXPECT_FALSE(l->boat_known);
  EXPECT_DOUBLE_EQ(l->sigma_horizontal_m, 1.5);
}

TEST(PoseEstimator, RelativeFrameTIsTrueNorth) {
  PoseEstimator est({});
  est.ingest("gps", boat_at(0, 0, 0));
  est.ingest("tether", offset(0, 30.0, 40.0, 5.0, 'T'));
  est.ingest("rov", rov(0, 5.0, 0.0));
  const auto s = est.state_at(0);
  ASSERT_TRUE(s);
  EXPECT_NEAR(s->position.x, 40.0, 1e-9);
  EXPECT_NEAR(s->position.y, 30.0, 1e-9);
  EXPECT_NEAR(s->tether_distance_m, 50.0, 1e-9);
  // Boat sigma 2.5, tether 1.5 + 0.05 * 50: in quadrature.
  EXPECT_NEAR(s->sigma_horizontal_m, std::hypot(2.5, 4.0), 1e-9);
}

TEST(PoseEstimator, RelativeFrameMIsTurnedByTheDeclination) {
  const auto run = [](PoseConfig config, std::optional<double> gps_magvar) {
    PoseEstimator est(config);
    protocol::GnssFix f = boat_at(0, 0, 0);
    f.magvar_deg = gps_magvar;
    est.ingest("gps", f);
    est.ingest("tether", offset(0, 10.0, 0.0, 5.0, 'M'));  // 10 m toward magnetic north
    est.ingest("rov", rov(0, 5.0, 0.0));
    return est.state_at(0);
  };
  PoseConfig configured;
  configured.declination_deg = 20.5;  // east: magnetic north is 20.5° east of true north
  const auto a = run(configured, std::nullopt);
  ASSERT_TRUE(a);
  EXPECT_NEAR(a->position.x, 10.0 * std::sin(deg_to_rad(20.5)), 1e-9);
  EXPECT_NEAR(a->position.y, 10.0 * std::cos(deg_to_rad(20.5)), 1e-9);
  // The same from the GPS's magnetic variation (the BU-353-S4 log's 20.5,
  // docs/protocols/nmea-kcf.md, "From boat fix and tether offset to the ROV").
  const auto b = run({}, 20.5);
  ASSERT_TRUE(b);
  EXPECT_NEAR(b->position.x, a->position.x, 1e-9);
  EXPECT_NEAR(b->position.y, a->position.y, 1e-9);
  // Neither: declination 0, and sigma says how little that is worth.
  const auto c = run({}, std::nullopt);
  ASSERT_TRUE(c);
  EXPECT_NEAR(c->position.x, 0.0, 1e-9);
  EXPECT_NEAR(c->position.y, 10.0, 1e-9);
  EXPECT_NEAR(c->sigma_horizontal_m,
              std::sqrt(2.5 * 2.5 + 2.0 * 2.0 + std::pow(10.0 * deg_to_rad(15.0), 2)), 1e-9);
  EXPECT_NEAR(a->sigma_horizontal_m,
              std::sqrt(2.5 * 2.5 + 2.0 * 2.0 + std::pow(10.0 * deg_to_rad(1.0), 2)), 1e-9);
}

TEST(PoseEstimator, RelativeFrameBIsTurnedByTheBoatHeadingFromHdtThenCogThenConfig) {
  const auto place = [](PoseConfig config, const std::vector<protocol::Record>& gps) {
    PoseEstimator est(config);
    for (const auto& r : gps) est.ingest("gps", r);
    est.ingest("tether", offset(0, 10.0, 0.0, 5.0, 'B'));  // 10 m ahead of the boat
    est.ingest("rov", rov(0, 5.0, 0.0));
    return est.state_at(0);
  };
  // True heading 90°: ahead is east.
  auto s = place({}, {boat_at(0, 0, 0), hdt(0, 90.0)});
  ASSERT_TRUE(s);
  EXPECT_NEAR(s->position.x, 10.0, 1e-9);
  EXPECT_NEAR(s->position.y, 0.0, 1e-9);
  EXPECT_EQ(s->boat_heading_source, HeadingSource::true_heading);
  // No heading at all: unknown, not a guess.
  s = place({}, {boat_at(0, 0, 0)});
  ASSERT_FALSE(s);
  EXPECT_EQ(s.error(), UnknownReason::no_boat_heading);
  // Course over ground while moving: 180° at 1.2 m/s puts ahead south.
  protocol::GnssFix moving = boat_at(0, 0, 0);
  moving.speed_mps = 1.2;
  moving.course_deg = 180.0;
  s = place({}, {moving});
  ASSERT_TRUE(s);
  EXPECT_NEAR(s->position.y, -10.0, 1e-9);
  EXPECT_EQ(s->boat_heading_source, HeadingSource::course_over_ground);
  // Drifting below the gate, COG means nothing; the configured heading stands in.
  protocol::GnssFix drifting = moving;
  drifting.speed_mps = 0.2;
  PoseConfig fallback;
  fallback.boat.heading_deg = 270.0;
  s = place(fallback, {drifting});
  ASSERT_TRUE(s);
  EXPECT_NEAR(s->position.x, -10.0, 1e-9);
  EXPECT_EQ(s->boat_heading_source, HeadingSource::configured);
  // The heading's uncertainty swings the offset: 30° of sigma over 10 m.
  EXPECT_NEAR(s->sigma_horizontal_m,
              std::sqrt(2.5 * 2.5 + 2.0 * 2.0 + std::pow(10.0 * deg_to_rad(30.0), 2)), 1e-9);
}

TEST(PoseEstimator, LeverArmWithoutHeadingWidensSigmaInsteadOfGuessing) {
  PoseConfig config;
  config.boat.lever_arm_forward_m = 3.0;
  config.boat.lever_arm_starboard_m = 4.0;
  PoseEstimator est(config);
  est.ingest("gps", boat_at(0, 0, 0));
  est.ingest("tether", offset(0, 0.0, 0.0, 5.0, 'T'));
  est.ingest("rov", rov(0, 5.0, 0.0));
  const auto s = est.state_at(0);
  ASSERT_TRUE(s);
  EXPECT_NEAR(s->position.x, 0.0, 1e-9);
  EXPECT_NEAR(s->sigma_horizontal_m, std::sqrt(2.5 * 2.5 + 1.5 * 1.5 + 5.0 * 5.0), 1e-9);
}

TEST(PoseEstimator, FixedBoatNeedsNoGps) {
  PoseConfig config;
  config.anchor = GeoAnchor{kLat0, kLon0, kGeoid, true, "config", 0};
  config.boat.position = BoatPositionSource::fixed;
  PoseEstimator est(config);
  EXPECT_FALSE(est.ray_needs(Source::gps));
  est.ingest("tether", offset(0, 3.0, 4.0, 2.0, 'T'));
  est.ingest("rov", rov(0, 2.0, 0.0));
  const auto s = est.state_at(0);
  ASSERT_TRUE(s);
  EXPECT_NEAR(s->position.x, 4.0, 1e-12);
  EXPECT_NEAR(s->position.y, 3.0, 1e-12);
  EXPECT_NEAR(s->sigma_horizontal_m, 1.5 + 0.05 * 5.0, 1e-12);
}

TEST(PoseEstimator, RovHeadingSources) {
  const auto heading = [](PoseConfig config, protocol::RovTelemetry r,
                          std::optional<double> magvar) {
    config.anchor = GeoAnchor{kLat0, kLon0, kGeoid, true, "config", 0};
    config.boat.position = BoatPositionSource::fixed;
    PoseEstimator est(config);
    if (magvar) {
      protocol::GnssFix f = boat_at(0, 0, 0);
      f.magvar_deg = magvar;
      est.ingest("gps", f);
    }
    est.ingest("tether", offset(0, 0, 0, 1, 'T'));
    est.ingest("rov", r);
    return est.state_at(0);
  };
  // The driver's true heading first.
  auto s = heading({}, rov(0, 1.0, 100.0, 90.0), 3.0);
  EXPECT_NEAR(s->heading_deg, 100.0, 1e-12);
  EXPECT_EQ(s->heading_source, HeadingSource::true_heading);
  EXPECT_NEAR(s->sigma_heading_deg, 3.0, 1e-12);
  // Magnetic only: plus the GPS variation.
  s = heading({}, rov(0, 1.0, std::nullopt, 355.0), 10.0);
  EXPECT_NEAR(s->heading_deg, 5.0, 1e-12);
  EXPECT_EQ(s->heading_source, HeadingSource::magnetic);
  EXPECT_NEAR(s->sigma_heading_deg, std::hypot(3.0, 1.0), 1e-12);
  // A configured declination overrides the driver's true heading.
  PoseConfig d;
  d.declination_deg = -4.0;
  s = heading(d, rov(0, 1.0, 100.0, 90.0), std::nullopt);
  EXPECT_NEAR(s->heading_deg, 86.0, 1e-12);
  EXPECT_EQ(s->heading_source, HeadingSource::magnetic);
  // No declination anywhere: 0, flagged, and 15° of it in sigma.
  s = heading({}, rov(0, 1.0, std::nullopt, 90.0), std::nullopt);
  EXPECT_NEAR(s->heading_deg, 90.0, 1e-12);
  EXPECT_EQ(s->heading_source, HeadingSource::magnetic_unknown_declination);
  EXPECT_NEAR(s->sigma_heading_deg, std::hypot(3.0, 15.0), 1e-12);
  // No heading: unknown.
  s = heading({}, rov(0, 1.0, std::nullopt, std::nullopt), std::nullopt);
  ASSERT_FALSE(s);
  EXPECT_EQ(s.error(), UnknownReason::no_heading);
}

TEST(PoseEstimator, AttitudeIsUsedWhenTelemetryHasIt) {
  PoseConfig config;
  config.anchor = GeoAnchor{kLat0, kLon0, kGeoid, true, "config", 0};
  config.boat.position = BoatPositionSource::fixed;
  PoseEstimator est(config);
  est.ingest("tether", offset(0, 0, 0, 1, 'T'));
  protocol::RovTelemetry r = rov(0, 1.0, 0.0);
  r.pitch_deg = 4.0;
  r.roll_deg = -2.0;
  est.ingest("rov", r);
  r = rov(kSecond, 1.0, 0.0);
  r.pitch_deg = 6.0;
  r.roll_deg = 0.0;
  est.ingest("rov", r);
  const auto s = est.state_at(kSecond / 2);
  ASSERT_TRUE(s);
  EXPECT_TRUE(s->attitude_measured);
  EXPECT_NEAR(s->pitch_deg, 5.0, 1e-12);
  EXPECT_NEAR(s->roll_deg, -1.0, 1e-12);

  config.rov.use_attitude = false;
  PoseEstimator level(config);
  level.ingest("tether", offset(0, 0, 0, 1, 'T'));
  r = rov(0, 1.0, 0.0);
  r.pitch_deg = 4.0;
  r.roll_deg = -2.0;
  level.ingest("rov", r);
  const auto l = level.state_at(0);
  EXPECT_FALSE(l->attitude_measured);
  EXPECT_DOUBLE_EQ(l->pitch_deg, 0.0);
}

TEST(PoseEstimator, OneSamplePerGpsEpochFromGgaAndRmc) {
  PoseEstimator est({});
  protocol::GnssFix gga = boat_at(kSecond, 0, 0);
  protocol::GnssFix rmc = gga;
  rmc.time = rx(kSecond + 40 * kMs);
  rmc.sentence = "RMC";
  rmc.speed_mps = 2.0;
  rmc.course_deg = 45.0;
  EXPECT_EQ(est.ingest("gps", gga).kind, Kind::accepted);
  const Geo elsewhere = offset_geo(kLat0, kLon0, kGeoid, 3.0, 0.0);
  rmc.lat_deg = elsewhere.lat;  // even if the RMC disagrees, the epoch's position is the GGA's
  rmc.lon_deg = elsewhere.lon;
  EXPECT_EQ(est.ingest("gps", rmc).kind, Kind::accepted);
  EXPECT_EQ(est.channels()[0].samples, 1u);  // boat_position
  EXPECT_EQ(est.channels()[2].samples, 1u);  // course over ground, from the RMC
}

TEST(PoseEstimator, SourceLatencyShiftsSamplesBack) {
  PoseConfig config;
  config.latency.rov_ms = 250.0;
  PoseEstimator est(config);
  EXPECT_EQ(*est.corrected_time(Source::rov, rx(kSecond)), kSecond - 250 * kMs);
  EXPECT_EQ(*est.corrected_time(Source::gps, rx(kSecond)), kSecond);
  EXPECT_FALSE(est.corrected_time(Source::gps, rx(-1)));
  EXPECT_FALSE(est.corrected_time(Source::gps, rx(PoseEstimator::kMaxTimeNs + 1)));
  est.ingest("rov", rov(kSecond, 7.0, 0.0));
  EXPECT_EQ(est.seen_until(Source::rov), kSecond - 250 * kMs);
}

TEST(PoseEstimator, IgnoresWhatItDoesNotUse) {
  PoseEstimator est({});
  EXPECT_EQ(est.ingest("echosounder", rov(0, 1, 1)).kind, Kind::ignored);
  EXPECT_EQ(est.ingest("sonar", ping(0, 3200)).kind, Kind::ignored);
  protocol::GnssSatellites gsv;
  EXPECT_EQ(est.ingest("gps", gsv).kind, Kind::ignored);
  EXPECT_EQ(est.ingest("rov", offset(0, 1, 1, 1)).kind, Kind::ignored);
  EXPECT_EQ(est.counters(Source::gps).ignored, 1u);
  EXPECT_EQ(est.counters(Source::rov).ignored, 1u);
  EXPECT_EQ(est.ingest("rov", rov(0, std::nullopt, std::nullopt)).kind, Kind::ignored);
}

// ---- rejection paths: each counted, each leaves the state as it was ----

class PoseRejections : public ::testing::Test {
 protected:
  void SetUp() override {
    ASSERT_EQ(est.ingest("gps", boat_at(10 * kSecond, 0, 0)).kind, Kind::accepted);
    ASSERT_EQ(est.ingest("tether", offset(10 * kSecond, 3, 4, 5)).kind, Kind::accepted);
    ASSERT_EQ(est.ingest("rov", rov(10 * kSecond, 5.0, 45.0)).kind, Kind::accepted);
    before = *est.state_at(11 * kSecond);
  }
  void expect_rejected(std::string_view device, const protocol::Record& r, Rejection why) {
    const Source s = *source_of_device(device);
    const std::uint64_t n = est.counters(s).rejected[static_cast<std::size_t>(why)];
    const IngestOutcome o = est.ingest(device, r);
    EXPECT_EQ(o.kind, Kind::rejected);
    EXPECT_EQ(o.reason, why) << to_string(o.reason) << ": " << o.detail;
    EXPECT_FALSE(o.detail.empty());
    EXPECT_EQ(est.counters(s).rejected[static_cast<std::size_t>(why)], n + 1);
    const auto after = est.state_at(11 * kSecond);
    ASSERT_TRUE(after);
    EXPECT_EQ(after->position, before.position) << o.detail;
    EXPECT_EQ(after->heading_deg, before.heading_deg) << o.detail;
    EXPECT_EQ(after->sigma_horizontal_m, before.sigma_horizontal_m) << o.detail;
  }
  PoseEstimator est{PoseConfig{}};
  RovState before;
};

TEST_F(PoseRejections, OutOfOrderAndDuplicates) {
  expect_rejected("gps", boat_at(9 * kSecond, 50, 0), Rejection::out_of_order);
  // The same receive time but another epoch: a duplicate. (The same epoch is the GGA and RMC
  // of one fix, merged: OneSamplePerGpsEpochFromGgaAndRmc.)
  protocol::GnssFix again = boat_at(10 * kSecond, 50, 0);
  again.utc = protocol::UtcTimeOfDay{12345};
  expect_rejected("gps", again, Rejection::duplicate);
  ASSERT_EQ(est.ingest("gps", hdt(10 * kSecond, 1.0)).kind, Kind::accepted);
  expect_rejected("gps", hdt(10 * kSecond, 2.0), Rejection::duplicate);
  expect_rejected("gps", hdt(9 * kSecond, 2.0), Rejection::out_of_order);
}

TEST_F(PoseRejections, BoatFixNonsense) {
  const double nan = std::nan("");
  protocol::GnssFix f = boat_at(10 * kSecond + 500 * kMs, 0, 0);
  f.utc = protocol::UtcTimeOfDay{1};
  auto with = [&](auto change) {
    protocol::GnssFix g = f;
    change(g);
    return g;
  };
  expect_rejected("gps", with([&](auto& g) { g.lat_deg = nan; }), Rejection::not_finite);
  expect_rejected("gps", with([&](auto& g) { g.lon_deg = kInf; }), Rejection::not_finite);
  expect_rejected("gps", with([&](auto& g) { g.lat_deg = 91.0; }), Rejection::out_of_range);
  expect_rejected("gps", with([&](auto& g) { g.lon_deg = -180.5; }), Rejection::out_of_range);
  expect_rejected("gps", with([&](auto& g) {
                    g.lat_deg = 0.0;
                    g.lon_deg = 0.0;
                  }),
                  Rejection::out_of_range);
  expect_rejected("gps", with([&](auto& g) { g.hdop = 0.0; }), Rejection::out_of_range);
  expect_rejected("gps", with([&](auto& g) { g.hdop = 25.0; }), Rejection::poor_fix);
  expect_rejected("gps", with([&](auto& g) { g.geoid_sep_m = 500.0; }), Rejection::out_of_range);
  expect_rejected("gps", with([&](auto& g) { g.speed_mps = -1.0; }), Rejection::out_of_range);
  expect_rejected("gps", with([&](auto& g) { g.course_deg = 361.0; }), Rejection::out_of_range);
  expect_rejected("gps", with([&](auto& g) { g.magvar_deg = nan; }), Rejection::not_finite);
  expect_rejected("gps", with([&](auto& g) { g.magvar_deg = 200.0; }), Rejection::out_of_range);
  // 1 km in half a second.
  const Geo far = offset_geo(kLat0, kLon0, kGeoid, 1000.0, 0.0);
  expect_rejected("gps", with([&](auto& g) {
                    g.lat_deg = far.lat;
                    g.lon_deg = far.lon;
                  }),
                  Rejection::jump);
  expect_rejected("gps", hdt(11 * kSecond, nan), Rejection::not_finite);
  expect_rejected("gps", hdt(11 * kSecond, 400.0), Rejection::out_of_range);
  protocol::GnssVelocity vtg;
  vtg.time = rx(11 * kSecond);
  vtg.course_true_deg = nan;
  expect_rejected("gps", vtg, Rejection::not_finite);
  vtg.course_true_deg = -3.0;
  expect_rejected("gps", vtg, Rejection::out_of_range);
  vtg.course_true_deg = 3.0;
  vtg.speed_mps = 1000.0;
  expect_rejected("gps", vtg, Rejection::out_of_range);
}

TEST_F(PoseRejections, TetherNonsense) {
  const std::int64_t t = 10 * kSecond + 200 * kMs;
  expect_rejected("tether", offset(t, std::nan(""), 0, 0), Rejection::not_finite);
  expect_rejected("tether", offset(t, 0, 0, kInf), Rejection::not_finite);
  expect_rejected("tether", offset(t, 1, 1, 1, 'X'), Rejection::out_of_range);
  expect_rejected("tether", offset(t, 250, 0, 0), Rejection::too_far);
  expect_rejected("tether", offset(t, 0, 0, 300), Rejection::too_far);
  expect_rejected("tether", offset(t, 3 + 40, 4, 5), Rejection::jump);  // 40 m in 0.2 s
  expect_rejected("tether", offset(10 * kSecond, 3, 4, 5), Rejection::duplicate);
  expect_rejected("tether", offset(9 * kSecond, 3, 4, 5), Rejection::out_of_order);
  // A GGA from a tether that has been sending offsets.
  expect_rejected("tether", fix(t, kLat0, kLon0), Rejection::wrong_mode);
  // "No solution" is not an error: counted as no_fix, the last offset held.
  EXPECT_EQ(est.ingest("tether", offset(t, 0, 0, 0, 'T', false)).kind, Kind::no_fix);
  EXPECT_EQ(est.counters(Source::tether).no_fix, 1u);
  EXPECT_TRUE(est.state_at(11 * kSecond));
  EXPECT_FALSE(est.state_at(12 * kSecond + 1));  // beyond tether.hold_max_s
  EXPECT_EQ(est.state_at(12 * kSecond + 1).error(), UnknownReason::no_tether);
}

TEST_F(PoseRejections, RovNonsense) {
  const std::int64_t t = 10 * kSecond + 100 * kMs;
  expect_rejected("rov", rov(t, std::nan(""), std::nullopt), Rejection::not_finite);
  expect_rejected("rov", rov(t + 1, -5.0, std::nullopt), Rejection::out_of_range);
  expect_rejected("rov", rov(t + 2, 9000.0, std::nullopt), Rejection::out_of_range);
  expect_rejected("rov", rov(t + 3, 50.0, std::nullopt), Rejection::jump);  // 45 m in 0.1 s
  expect_rejected("rov", rov(t + 4, std::nullopt, 361.0), Rejection::out_of_range);
  expect_rejected("rov", rov(t + 5, std::nullopt, -kInf), Rejection::not_finite);
  expect_rejected("rov", rov(t + 6, std::nullopt, std::nullopt, std::nan("")),
                  Rejection::not_finite);
  protocol::RovTelemetry tilted = rov(t + 7, std::nullopt, std::nullopt);
  tilted.pitch_deg = 95.0;
  tilted.roll_deg = 0.0;
  expect_rejected("rov", tilted, Rejection::out_of_range);
  tilted.time = rx(t + 8);
  tilted.pitch_deg = std::nan("");
  expect_rejected("rov", tilted, Rejection::not_finite);
  expect_rejected("rov", rov(t + 8, 5.0, 45.0), Rejection::duplicate);
  expect_rejected("rov", rov(t, 5.0, 45.0), Rejection::out_of_order);
  protocol::RovTelemetry bad_time = rov(-5, 5.0, 45.0);
  expect_rejected("rov", bad_time, Rejection::bad_time);
}

TEST_F(PoseRejections, ABadFieldDoesNotCostTheGoodOnes) {
  const std::int64_t t = 10 * kSecond + 500 * kMs;
  const IngestOutcome o = est.ingest("rov", rov(t, std::nan(""), 90.0));
  EXPECT_EQ(o.kind, Kind::rejected);
  EXPECT_EQ(o.reason, Rejection::not_finite);
  EXPECT_EQ(est.counters(Source::rov).accepted, 2u);  // the heading went in
  EXPECT_NEAR(est.state_at(t)->heading_deg, 90.0, 1e-12);
  EXPECT_DOUBLE_EQ(est.state_at(t)->position.z, -5.0);  // the depth did not
}

TEST_F(PoseRejections, ThreeJumpsInARowAreBelieved) {
  // The depth sensor really moved (re-zeroed): after three "jumps" the new value is taken.
  const std::int64_t t = 10 * kSecond;
  EXPECT_EQ(est.ingest("rov", rov(t + 100 * kMs, 40.0, 45.0)).reason, Rejection::jump);
  EXPECT_EQ(est.ingest("rov", rov(t + 200 * kMs, 40.0, 45.0)).reason, Rejection::jump);
  EXPECT_EQ(est.ingest("rov", rov(t + 300 * kMs, 40.0, 45.0)).kind, Kind::accepted);
  EXPECT_DOUBLE_EQ(est.state_at(t + 300 * kMs)->position.z, -40.0);
}

TEST_F(PoseRejections, TetherFixFarFromTheBoatIsRejected) {
  PoseEstimator abs({});
  abs.ingest("gps", boat_at(0, 0, 0));
  const Geo far = offset_geo(kLat0, kLon0, kGeoid, 0.0, 300.0);
  const IngestOutcome o = abs.ingest("tether", fix(0, far.lat, far.lon));
  EXPECT_EQ(o.kind, Kind::rejected);
  EXPECT_EQ(o.reason, Rejection::too_far);
  // And an offset on a tether already in absolute mode is the wrong mode.
  const Geo near = offset_geo(kLat0, kLon0, kGeoid, 0.0, 30.0);
  EXPECT_EQ(abs.ingest("tether", fix(kSecond, near.lat, near.lon)).kind, Kind::accepted);
  EXPECT_EQ(abs.ingest("tether", offset(2 * kSecond, 1, 1, 1)).reason, Rejection::wrong_mode);
}

TEST_F(PoseRejections, AbsoluteTetherFixThatJumpsIsRejectedAndNamed) {
  PoseEstimator abs({});
  abs.ingest("gps", boat_at(0, 0, 0));
  const Geo near = offset_geo(kLat0, kLon0, kGeoid, 0.0, 30.0);
  ASSERT_EQ(abs.ingest("tether", fix(0, near.lat, near.lon)).kind, Kind::accepted);
  // 20 m in a second from the last fix: faster than tether.rov_speed_mps allows.
  const Geo jumped = offset_geo(kLat0, kLon0, kGeoid, 20.0, 30.0);
  const IngestOutcome o = abs.ingest("tether", fix(kSecond, jumped.lat, jumped.lon));
  EXPECT_EQ(o.kind, Kind::rejected);
  EXPECT_EQ(o.reason, Rejection::jump);
  EXPECT_NE(o.detail.find("tether fix 20.0 m from the last one 1.00 s before"), std::string::npos)
      << o.detail;
  // A step the speed allows is a fix.
  const Geo moved = offset_geo(kLat0, kLon0, kGeoid, 0.5, 30.0);
  EXPECT_EQ(abs.ingest("tether", fix(2 * kSecond, moved.lat, moved.lon)).kind, Kind::accepted);
}

// The names STATUS, the API and the logs print (docs/api.md): one table each, read both ways.
TEST(PoseEstimator, NamesOfSourcesRejectionsAndUnknownReasons) {
  using namespace cavemap::mapping::pose;
  auto round_trip = [](const auto& names) {
    for (const auto& e : names.entries) EXPECT_EQ(names.value(e.name), e.value) << e.name;
  };
  round_trip(kSourceNames);
  round_trip(kRejectionNames);
  round_trip(kUnknownReasonNames);
  round_trip(kTetherModeNames);
  EXPECT_EQ(to_string(Source::tether), "tether");
  EXPECT_EQ(to_string(Rejection::head_fault), "head_fault");
  EXPECT_EQ(to_string(HeadingSource::true_heading), "true");
  EXPECT_EQ(to_string(UnknownReason::no_boat_heading), "no_boat_heading");
  EXPECT_EQ(kTetherModeNames.name(TetherMode::detect), "detect");
}
