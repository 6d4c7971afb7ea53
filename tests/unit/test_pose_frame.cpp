// The local frame against GeographicLib's own values, and docs/protocols/nmea-kcf.md, "From boat
// fix and tether offset to the ROV"'s test vector.
#include <gtest/gtest.h>

#include <cmath>
#include <tuple>

#include <GeographicLib/Geodesic.hpp>
#include <GeographicLib/LocalCartesian.hpp>

#include "cavemap/mapping/pose/angles.hpp"
#include "cavemap/mapping/pose/local_frame.hpp"
#include "cavemap/mapping/pose/pose_estimator.hpp"
#include "pose_test_records.hpp"

using namespace cavemap;
using namespace cavemap::mapping::pose;
using namespace cavemap::test::pose;

TEST(PoseFrame, MatchesGeographicLibBothWays) {
  const GeoAnchor anchor{36.0455, 14.1945, 38.4, true, "config", 0};
  const LocalFrame frame(anchor);
  GeographicLib::LocalCartesian reference(anchor.lat_deg, anchor.lon_deg, anchor.height_m);
  for (const auto& [lat, lon, h] :
       {std::tuple{36.0461, 14.1931, 38.4}, std::tuple{36.0402, 14.2010, 10.0},
        std::tuple{36.0455, 14.1945, 38.4}}) {
    double x = 0, y = 0, z = 0;
    reference.Forward(lat, lon, h, x, y, z);
    const mapping::Vec3 v = frame.to_local({lat, lon, h});
    EXPECT_DOUBLE_EQ(v.x, x);
    EXPECT_DOUBLE_EQ(v.y, y);
    EXPECT_DOUBLE_EQ(v.z, z);
    const Geodetic g = frame.to_geodetic(v);
    EXPECT_NEAR(g.lat_deg, lat, 1e-12);
    EXPECT_NEAR(g.lon_deg, lon, 1e-12);
    EXPECT_NEAR(g.height_m, h, 1e-6);
  }
}

TEST(PoseFrame, CopiesAreIndependentAndEqual) {
  LocalFrame a(GeoAnchor{10.0, 20.0, 0.0, true, "config", 0});
  LocalFrame b = a;
  a = LocalFrame(GeoAnchor{-33.0, 151.0, 5.0, true, "config", 0});
  EXPECT_DOUBLE_EQ(b.anchor().lat_deg, 10.0);
  EXPECT_NEAR(b.to_local({10.0, 20.0, 0.0}).x, 0.0, 1e-9);
  EXPECT_NEAR(a.to_local({-33.0, 151.0, 5.0}).y, 0.0, 1e-9);
}

// docs/protocols/nmea-kcf.md, "From boat fix and tether offset to the ROV": the antenna at 20.5° N,
// -87.2° E, h = -10.0 m (ellipsoidal); local point E = -4.617, N = 10.388, 18.62 m down
// gives 20.50009383°, -87.20004426°, h = -28.620 m.
TEST(PoseFrame, ReferenceTestVectorInTheFrame) {
  const LocalFrame frame(GeoAnchor{20.5, -87.2, -10.0, true, "config", 0});
  const Geodetic g = frame.to_geodetic({-4.617, 10.388, -18.62});
  EXPECT_NEAR(g.lat_deg, 20.50009383, 2e-8);
  EXPECT_NEAR(g.lon_deg, -87.20004426, 2e-8);
  EXPECT_NEAR(g.height_m, -28.620, 1e-3);
}

// The same vector end to end: boat fix, true heading 30°, lever arm (-2.0, 0.5), tether offset
// in frame T (12.37, -4.05, 18.62), depth 18.62 m. The antenna sits at mean sea level here
// (geoid separation -10, MSL altitude 0), so the anchor is the test vector's antenna.
TEST(PoseFrame, ReferenceTestVectorThroughTheEstimator) {
  mapping::pose::PoseConfig config;
  config.boat.lever_arm_forward_m = -2.0;
  config.boat.lever_arm_starboard_m = 0.5;
  PoseEstimator est(config);
  const std::int64_t t = 5 * kSecond;
  protocol::GnssFix f = fix(t, 20.5, -87.2, -10.0);
  f.alt_msl_m = 0.0;
  ASSERT_EQ(est.ingest("gps", f).kind, IngestOutcome::Kind::accepted);
  ASSERT_EQ(est.ingest("gps", hdt(t, 30.0)).kind, IngestOutcome::Kind::accepted);
  ASSERT_EQ(est.ingest("tether", offset(t, 12.37, -4.05, 18.62, 'T')).kind,
            IngestOutcome::Kind::accepted);
  ASSERT_EQ(est.ingest("rov", rov(t, 18.62, 0.0)).kind, IngestOutcome::Kind::accepted);

  ASSERT_TRUE(est.frame());
  EXPECT_DOUBLE_EQ(est.frame()->anchor().lat_deg, 20.5);
  EXPECT_DOUBLE_EQ(est.frame()->anchor().lon_deg, -87.2);
  EXPECT_DOUBLE_EQ(est.frame()->anchor().height_m, -10.0);
  EXPECT_EQ(est.frame()->anchor().source, "gps");

  const auto s = est.state_at(t);
  ASSERT_TRUE(s) << to_string(s.error());
  EXPECT_NEAR(s->position.x, -4.617, 5e-4);
  EXPECT_NEAR(s->position.y, 10.388, 5e-4);
  EXPECT_DOUBLE_EQ(s->position.z, -18.62);
  const Geodetic g = est.frame()->to_geodetic(s->position);
  EXPECT_NEAR(g.lat_deg, 20.50009383, 1e-8);
  EXPECT_NEAR(g.lon_deg, -87.20004426, 1e-8);
  EXPECT_NEAR(g.height_m, -28.620, 1e-3);

  // "Geodesic::WGS84().Direct gives the same latitude and longitude to 1e-8°."
  double lat2 = 0, lon2 = 0;
  GeographicLib::Geodesic::WGS84().Direct(20.5, -87.2,
                                          rad_to_deg(std::atan2(s->position.x, s->position.y)),
                                          std::hypot(s->position.x, s->position.y), lat2, lon2);
  EXPECT_NEAR(g.lat_deg, lat2, 1e-8);
  EXPECT_NEAR(g.lon_deg, lon2, 1e-8);
}

TEST(PoseFrame, AnchorIsTheFirstGoodFixAtMeanSeaLevel) {
  PoseEstimator est({});
  std::optional<GeoAnchor> told;
  est.on_anchor([&](const GeoAnchor& a) { told = a; });
  EXPECT_EQ(est.ingest("gps", no_fix(kSecond)).kind, IngestOutcome::Kind::no_fix);
  EXPECT_FALSE(est.frame());
  ASSERT_EQ(est.ingest("gps", fix(2 * kSecond, 36.0455, 14.1945, 38.4)).kind,
            IngestOutcome::Kind::accepted);
  ASSERT_TRUE(told);
  EXPECT_DOUBLE_EQ(told->lat_deg, 36.0455);
  EXPECT_DOUBLE_EQ(told->lon_deg, 14.1945);
  EXPECT_DOUBLE_EQ(told->height_m, 38.4);  // MSL 0 + geoid separation; not the antenna's 1.5 m
  EXPECT_TRUE(told->geoid_known);
  EXPECT_EQ(told->utc_ns, kUtcEpochNs + 2 * kSecond);

  // A later fix: its local position is GeographicLib's, in the anchor's frame.
  const protocol::GnssFix later = fix(3 * kSecond, 36.04552, 14.19452, 38.4);
  ASSERT_EQ(est.ingest("gps", later).kind, IngestOutcome::Kind::accepted);
  ASSERT_EQ(est.ingest("tether", offset(3 * kSecond, 0.0, 0.0, 0.0)).kind,
            IngestOutcome::Kind::accepted);
  ASSERT_EQ(est.ingest("rov", rov(3 * kSecond, 1.0, 0.0)).kind, IngestOutcome::Kind::accepted);
  const auto s = est.state_at(3 * kSecond);
  ASSERT_TRUE(s);
  GeographicLib::LocalCartesian reference(36.0455, 14.1945, 38.4);
  double x = 0, y = 0, z = 0;
  reference.Forward(36.04552, 14.19452, 38.4, x, y, z);
  EXPECT_NEAR(s->boat_antenna.x, x, 1e-9);
  EXPECT_NEAR(s->boat_antenna.y, y, 1e-9);
  EXPECT_NEAR(s->position.x, x, 1e-9);
  EXPECT_NEAR(s->position.y, y, 1e-9);
  // The anchor never moves once set.
  EXPECT_DOUBLE_EQ(est.frame()->anchor().lat_deg, 36.0455);
}

TEST(PoseFrame, AFixWithoutGeoidSeparationAnchorsOnTheEllipsoidAndSaysSo) {
  PoseEstimator est({});
  protocol::GnssFix f = fix(kSecond, 36.0, 14.0);
  f.geoid_sep_m.reset();
  f.sentence = "RMC";
  est.ingest("gps", f);
  ASSERT_TRUE(est.frame());
  EXPECT_FALSE(est.frame()->anchor().geoid_known);
  EXPECT_DOUBLE_EQ(est.frame()->anchor().height_m, 0.0);
}

TEST(PoseFrame, AConfiguredAnchorWinsOverFixes) {
  mapping::pose::PoseConfig config;
  config.anchor = GeoAnchor{36.0, 14.0, 40.0, true, "config", 0};
  PoseEstimator est(config);
  bool told = false;
  est.on_anchor([&](const GeoAnchor&) { told = true; });
  ASSERT_TRUE(est.frame());
  est.ingest("gps", fix(kSecond, 36.001, 14.0));
  EXPECT_FALSE(told);
  EXPECT_DOUBLE_EQ(est.frame()->anchor().lat_deg, 36.0);
  EXPECT_EQ(est.frame()->anchor().source, "config");
}

TEST(PoseFrame, AnAbsoluteTetherFixAnchorsWhenNoBoatFixCameFirst) {
  PoseEstimator est({});
  est.ingest("tether", fix(kSecond, 36.0, 14.0, 39.0));
  ASSERT_TRUE(est.frame());
  EXPECT_EQ(est.frame()->anchor().source, "tether");
  EXPECT_EQ(est.tether_mode(), TetherMode::absolute);
}
