// The `pose` config section, read through cavemapd's own parser (docs/config.md).
#include <gtest/gtest.h>

#include "cavemap/daemon/config.hpp"
#include "test_support.hpp"

using namespace cavemap;
using namespace cavemap::mapping::pose;

namespace {
std::string error_of(std::string_view text) {
  auto c = daemon::parse_config(text);
  return c ? "" : c.error();
}
}  // namespace

TEST(PoseConfig, DefaultsWhenAbsent) {
  auto c = daemon::parse_config("{}");
  ASSERT_TRUE(c) << c.error();
  const PoseConfig& p = c->pose;
  EXPECT_TRUE(p.enabled);
  EXPECT_FALSE(p.anchor);
  EXPECT_DOUBLE_EQ(p.max_wait_ms, 1500.0);
  EXPECT_DOUBLE_EQ(p.hold_tolerance, 0.1);
  EXPECT_EQ(p.tether.mode, TetherMode::detect);
  EXPECT_EQ(p.boat.position, BoatPositionSource::gps);
  EXPECT_FALSE(p.declination_deg);
  EXPECT_FALSE(p.boat.heading_deg);
  EXPECT_DOUBLE_EQ(p.tether.sigma_m, 1.5);
  EXPECT_TRUE(p.rov.use_attitude);
}

TEST(PoseConfig, SampleFileCarriesTheDefaults) {
  auto c = daemon::load_config(test::source_dir() / "systemd/cavemapd.sample.json");
  ASSERT_TRUE(c) << c.error();
  ASSERT_TRUE(c->source.contains("pose"));
  for (const char* section : {"latency", "boat", "tether", "rov"}) {
    EXPECT_TRUE(c->source["pose"].contains(section)) << section;
  }
  auto d = daemon::parse_config("{}");
  const PoseConfig& s = c->pose;
  const PoseConfig& p = d->pose;
  EXPECT_EQ(s.enabled, p.enabled);
  EXPECT_EQ(s.anchor.has_value(), p.anchor.has_value());
  EXPECT_EQ(s.max_wait_ms, p.max_wait_ms);
  EXPECT_EQ(s.hold_tolerance, p.hold_tolerance);
  EXPECT_EQ(s.max_pending_pings, p.max_pending_pings);
  EXPECT_EQ(s.declination_sigma_deg, p.declination_sigma_deg);
  EXPECT_EQ(s.declination_unknown_sigma_deg, p.declination_unknown_sigma_deg);
  EXPECT_EQ(s.latency.gps_ms, p.latency.gps_ms);
  EXPECT_EQ(s.latency.sonar_ms, p.latency.sonar_ms);
  EXPECT_EQ(s.boat.gps_sigma_m, p.boat.gps_sigma_m);
  EXPECT_EQ(s.boat.max_hdop, p.boat.max_hdop);
  EXPECT_EQ(s.boat.drift_mps, p.boat.drift_mps);
  EXPECT_EQ(s.boat.hold_max_s, p.boat.hold_max_s);
  EXPECT_EQ(s.boat.max_speed_mps, p.boat.max_speed_mps);
  EXPECT_EQ(s.boat.cog_min_speed_mps, p.boat.cog_min_speed_mps);
  EXPECT_EQ(s.boat.heading_hold_max_s, p.boat.heading_hold_max_s);
  EXPECT_EQ(s.boat.lever_arm_forward_m, p.boat.lever_arm_forward_m);
  EXPECT_EQ(s.tether.mode, p.tether.mode);
  EXPECT_EQ(s.tether.sigma_per_m, p.tether.sigma_per_m);
  EXPECT_EQ(s.tether.max_range_m, p.tether.max_range_m);
  EXPECT_EQ(s.tether.hold_max_s, p.tether.hold_max_s);
  EXPECT_EQ(s.rov.depth_sigma_m, p.rov.depth_sigma_m);
  EXPECT_EQ(s.rov.max_depth_m, p.rov.max_depth_m);
  EXPECT_EQ(s.rov.min_depth_m, p.rov.min_depth_m);
  EXPECT_EQ(s.rov.turn_rate_dps, p.rov.turn_rate_dps);
  EXPECT_EQ(s.rov.use_attitude, p.rov.use_attitude);
  EXPECT_EQ(s.rov.attitude_hold_max_s, p.rov.attitude_hold_max_s);
  EXPECT_EQ(s.declination_deg.has_value(), p.declination_deg.has_value());
  EXPECT_EQ(s.latency.tether_ms, p.latency.tether_ms);
  EXPECT_EQ(s.latency.rov_ms, p.latency.rov_ms);
  EXPECT_EQ(s.boat.position, p.boat.position);
  EXPECT_EQ(s.boat.true_heading_sigma_deg, p.boat.true_heading_sigma_deg);
  EXPECT_EQ(s.boat.cog_sigma_deg, p.boat.cog_sigma_deg);
  EXPECT_EQ(s.boat.heading_deg.has_value(), p.boat.heading_deg.has_value());
  EXPECT_EQ(s.boat.fixed_heading_sigma_deg, p.boat.fixed_heading_sigma_deg);
  EXPECT_EQ(s.boat.turn_rate_dps, p.boat.turn_rate_dps);
  EXPECT_EQ(s.boat.lever_arm_starboard_m, p.boat.lever_arm_starboard_m);
  EXPECT_EQ(s.tether.sigma_m, p.tether.sigma_m);
  EXPECT_EQ(s.tether.rov_speed_mps, p.tether.rov_speed_mps);
  EXPECT_EQ(s.rov.vertical_speed_mps, p.rov.vertical_speed_mps);
  EXPECT_EQ(s.rov.depth_hold_max_s, p.rov.depth_hold_max_s);
  EXPECT_EQ(s.rov.compass_sigma_deg, p.rov.compass_sigma_deg);
  EXPECT_EQ(s.rov.heading_hold_max_s, p.rov.heading_hold_max_s);
}

TEST(PoseConfig, EveryKeyIsRead) {
  auto c = daemon::parse_config(R"({"pose": {
    "enabled": true,
    "anchor": {"lat_deg": 36.0455, "lon_deg": 14.1945, "height_m": 38.4},
    "max_wait_ms": 800, "hold_tolerance": 0.25, "max_pending_pings": 100,
    "latency": {"gps_ms": 150, "tether_ms": 50, "rov_ms": 20, "sonar_ms": 10},
    "declination_deg": 2.5, "declination_sigma_deg": 0.5, "declination_unknown_sigma_deg": 20,
    "boat": {"position": "fixed", "gps_sigma_m": 1.0, "max_hdop": 5, "drift_mps": 0.1,
             "hold_max_s": 60, "max_speed_mps": 5, "true_heading_sigma_deg": 0.5,
             "cog_sigma_deg": 8, "cog_min_speed_mps": 0.8, "heading_deg": 270,
             "fixed_heading_sigma_deg": 10, "turn_rate_dps": 1, "heading_hold_max_s": 30,
             "lever_arm_forward_m": -2.0, "lever_arm_starboard_m": 0.5},
    "tether": {"mode": "relative", "sigma_m": 2.0, "sigma_per_m": 0.1, "max_range_m": 110,
               "rov_speed_mps": 1.0, "hold_max_s": 3},
    "rov": {"depth_sigma_m": 0.05, "min_depth_m": -1, "max_depth_m": 152, "vertical_speed_mps": 0.5,
            "depth_hold_max_s": 1, "compass_sigma_deg": 2, "turn_rate_dps": 45,
            "heading_hold_max_s": 1.5, "use_attitude": false, "attitude_hold_max_s": 1}
  }})");
  ASSERT_TRUE(c) << c.error();
  const PoseConfig& p = c->pose;
  ASSERT_TRUE(p.anchor);
  EXPECT_DOUBLE_EQ(p.anchor->lat_deg, 36.0455);
  EXPECT_DOUBLE_EQ(p.anchor->height_m, 38.4);
  EXPECT_TRUE(p.anchor->geoid_known);
  EXPECT_EQ(p.anchor->source, "config");
  EXPECT_DOUBLE_EQ(p.max_wait_ms, 800.0);
  EXPECT_DOUBLE_EQ(p.hold_tolerance, 0.25);
  EXPECT_EQ(p.max_pending_pings, 100u);
  EXPECT_DOUBLE_EQ(p.latency.gps_ms, 150.0);
  EXPECT_DOUBLE_EQ(p.latency.sonar_ms, 10.0);
  EXPECT_DOUBLE_EQ(*p.declination_deg, 2.5);
  EXPECT_DOUBLE_EQ(p.declination_unknown_sigma_deg, 20.0);
  EXPECT_EQ(p.boat.position, BoatPositionSource::fixed);
  EXPECT_DOUBLE_EQ(*p.boat.heading_deg, 270.0);
  EXPECT_DOUBLE_EQ(p.boat.lever_arm_forward_m, -2.0);
  EXPECT_DOUBLE_EQ(p.boat.lever_arm_starboard_m, 0.5);
  EXPECT_DOUBLE_EQ(p.boat.heading_hold_max_s, 30.0);
  EXPECT_EQ(p.tether.mode, TetherMode::relative);
  EXPECT_DOUBLE_EQ(p.tether.max_range_m, 110.0);
  EXPECT_DOUBLE_EQ(p.rov.max_depth_m, 152.0);
  EXPECT_FALSE(p.rov.use_attitude);
  EXPECT_DOUBLE_EQ(p.rov.heading_hold_max_s, 1.5);
}

TEST(PoseConfig, NullMeansNone) {
  auto c = daemon::parse_config(
      R"({"pose": {"anchor": null, "declination_deg": null, "boat": {"heading_deg": null}}})");
  ASSERT_TRUE(c) << c.error();
  EXPECT_FALSE(c->pose.anchor);
  EXPECT_FALSE(c->pose.declination_deg);
  EXPECT_FALSE(c->pose.boat.heading_deg);
  auto no_height = daemon::parse_config(R"({"pose": {"anchor": {"lat_deg": 1, "lon_deg": 2}}})");
  ASSERT_TRUE(no_height) << no_height.error();
  EXPECT_FALSE(no_height->pose.anchor->geoid_known);
}

TEST(PoseConfig, ErrorsNameTheKeyPath) {
  EXPECT_EQ(error_of(R"({"pose": {"colour": 1}})"), "pose.colour: unknown key");
  EXPECT_EQ(error_of(R"({"pose": {"boat": {"lever_arm": 1}}})"),
            "pose.boat.lever_arm: unknown key");
  EXPECT_EQ(error_of(R"({"pose": {"tether": {"mode": "sideways"}}})"),
            "pose.tether.mode: \"sideways\" is not one of detect, absolute, relative");
  EXPECT_EQ(error_of(R"({"pose": {"boat": {"position": "moon"}}})"),
            "pose.boat.position: \"moon\" is not one of gps, fixed");
  EXPECT_EQ(error_of(R"({"pose": {"anchor": {"lat_deg": 91, "lon_deg": 0}}})"),
            "pose.anchor.lat_deg: 91 is out of range (-90..90)");
  EXPECT_EQ(error_of(R"({"pose": {"anchor": {"lon_deg": 0}}})"),
            "pose.anchor.lat_deg: required (the site origin's WGS84 position)");
  EXPECT_EQ(error_of(R"({"pose": {"anchor": {"lat_deg": 0, "lon_deg": 0, "h": 3}}})"),
            "pose.anchor.h: unknown key");
  EXPECT_EQ(error_of(R"({"pose": {"anchor": 5}})"),
            "pose.anchor: expected an object, got an integer");
  EXPECT_EQ(error_of(R"({"pose": {"max_wait_ms": -1}})"),
            "pose.max_wait_ms: -1 is out of range (0..60000)");
  EXPECT_EQ(error_of(R"({"pose": {"declination_deg": "east"}})"),
            "pose.declination_deg: expected a number, got \"east\"");
  EXPECT_EQ(error_of(R"({"pose": {"rov": {"use_attitude": 1}}})"),
            "pose.rov.use_attitude: expected true or false, got 1");
  EXPECT_EQ(error_of(R"({"pose": {"latency": {"gps_ms": 20000}}})"),
            "pose.latency.gps_ms: 20000 is out of range (0..10000)");
  EXPECT_EQ(error_of(R"({"pose": []})"), "pose: expected an object, got an array");
  EXPECT_EQ(error_of(R"({"pose": {"max_pending_pings": 0}})"),
            "pose.max_pending_pings: 0 is out of range (1..1000000)");
}
