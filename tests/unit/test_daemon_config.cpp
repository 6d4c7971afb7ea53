#include <gtest/gtest.h>

#include <sys/stat.h>

#include <filesystem>
#include <fstream>

#include <nlohmann/json.hpp>

#include "cavemap/daemon/config.hpp"
#include "cavemap/mapping/fan_config.hpp"
#include "cavemap/mapping/localise/localise_config.hpp"
#include "cavemap/protocol/common/config_reader.hpp"
#include "test_support.hpp"

using namespace cavemap;

namespace {
std::string error_of(std::string_view text) {
  auto c = daemon::parse_config(text);
  return c ? "" : c.error();
}
}  // namespace

TEST(DaemonConfig, SampleConfigParsesAsIs) {
  auto c = daemon::load_config(test::source_dir() / "systemd/cavemapd.sample.json");
  ASSERT_TRUE(c) << c.error();
  EXPECT_EQ(c->api.port, 4730u);
  EXPECT_EQ(c->api.bind, "127.0.0.1");
  EXPECT_EQ(c->state_dir, "/var/lib/cavemap");
  ASSERT_EQ(c->devices.size(), 4u);
  EXPECT_EQ(c->devices[0].name, "sonar");
  EXPECT_EQ(c->devices[3].name, "gps");
  EXPECT_TRUE(c->source.is_object());
  // The sample shows the fan model's keys at their defaults.
  {
    const nlohmann::json& fan = c->source.at("map").at("beam").at("fan");
    protocol::ConfigNode node(fan, "map.beam.fan");
    EXPECT_EQ(mapping::parse_fan_params(node), mapping::FanParams{});
    for (const char* key : {"arc_offset_m", "unsupported_share", "support_depth_m",
                            "first_observation_p", "arc_half_depth_m"}) {
      EXPECT_TRUE(fan.contains(key)) << "map.beam.fan." << key << " is not in the sample";
    }
  }
  // The sample shows the localisation's every key at its default.
  const nlohmann::json& shown = c->source.at("localise");
  protocol::ConfigNode node(shown, "localise");
  EXPECT_EQ(mapping::localise::parse_localise_config(node), mapping::localise::LocaliseConfig{});
  for (const char* key :
       {"particles", "resample_threshold", "resample_min_pings", "map_delay_pings", "seed",
        "horizontal_tau_s", "vertical_tau_s", "heading_tau_s", "motion_smoothing_s", "sigma_scale",
        "min_horizontal_sigma_m", "min_vertical_sigma_m", "min_heading_sigma_deg",
        "likelihood_weight", "match"}) {
    EXPECT_TRUE(shown.contains(key)) << "localise." << key << " is not in the sample";
  }
  for (const char* key : {"range_sigma_m", "outlier_weight", "unexplained_sigmas", "occupied_p",
                          "free_p", "in_plane_rays", "out_of_plane_rays", "in_plane_width_deg",
                          "out_of_plane_width_deg", "min_range_m"}) {
    EXPECT_TRUE(shown.at("likelihood").contains(key))
        << "localise.likelihood." << key << " is not in the sample";
  }
  for (const char* key :
       {"range_sigma_m", "measurement_weight", "gate_sigmas", "occupied_p", "out_of_plane_rays",
        "surface_offset_cells", "lateral_step_m", "max_incidence_deg"}) {
    EXPECT_TRUE(shown.at("kalman").contains(key))
        << "localise.kalman." << key << " is not in the sample";
  }
  for (const char* key : {"enabled", "max_lag_s", "min_particles"}) {
    EXPECT_TRUE(shown.at("live").contains(key))
        << "localise.live." << key << " is not in the sample";
  }
  EXPECT_FALSE(c->localise.live.enabled) << "the live filter is off by default";
}

TEST(DaemonConfig, EmptyObjectGivesDefaults) {
  auto c = daemon::parse_config("{}");
  ASSERT_TRUE(c) << c.error();
  EXPECT_TRUE(c->devices.empty());
  EXPECT_EQ(c->log_level, spdlog::level::info);
  EXPECT_EQ(c->api.idle_timeout, std::chrono::seconds(300));
}

TEST(DaemonConfig, CommentsAreAllowed) {
  auto c = daemon::parse_config("// top\n{ /* inline */ \"log_level\": \"debug\" // end\n}");
  ASSERT_TRUE(c) << c.error();
  EXPECT_EQ(c->log_level, spdlog::level::debug);
}

TEST(DaemonConfig, DisabledDevicesAreLeftOut) {
  auto c = daemon::parse_config(R"({"devices":{"sonar":{"enabled":false},"gps":{}}})");
  ASSERT_TRUE(c) << c.error();
  ASSERT_EQ(c->devices.size(), 1u);
  EXPECT_EQ(c->devices[0].name, "gps");
}

TEST(DaemonConfig, ErrorsNameTheKeyPath) {
  EXPECT_EQ(error_of(R"({"devices":{"sonar":{"baud":115201}}})"),
            "devices.sonar.baud: 115201 is not a supported baud rate");
  EXPECT_EQ(error_of(R"({"devices":{"echosounder":{}}})"), "devices.echosounder: unknown key");
  EXPECT_EQ(error_of(R"({"log_level":"loud"})"),
            "log_level: \"loud\" is not one of trace, debug, info, warn, error, critical, off");
  EXPECT_EQ(error_of(R"({"api":{"port":70000}})"), "api.port: 70000 is out of range (0..65535)");
  EXPECT_EQ(error_of(R"({"api":{"bind":"nowhere"}})"),
            "api.bind: \"nowhere\" is not an IP address");
  EXPECT_EQ(error_of(R"({"api":{"bind":"0.0.0.0"}})"),
            "api.token: required when api.bind (0.0.0.0) is not a loopback address");
  EXPECT_EQ(error_of(R"({"state_dir":""})"), "state_dir: must not be empty");
  EXPECT_EQ(error_of(R"({"pose":{"enabled":false},"localise":{"live":{"enabled":true}}})"),
            "localise: live.enabled needs pose.enabled: the filter corrects the pose estimator's "
            "pose");
  EXPECT_EQ(error_of(R"({"localise":{"method":"scan_graph","live":{"enabled":true}}})"),
            "localise: method scan_graph solves a whole dive at once: offline only (cavemap map "
            "--localise), not with live.enabled");
  EXPECT_EQ(error_of(R"({"localise":{"scan_graph":{"planes":"some"}}})"),
            "localise.scan_graph.planes: \"some\" is not one of all, horizontal, vertical, none");
  EXPECT_EQ(error_of(R"({"localise":{"live":{"max_lag_s":0}}})"),
            "localise.live.max_lag_s: 0 is out of range (0.01..3600)");
  EXPECT_EQ(error_of(R"({"api":[]})"), "api: expected an object, got an array");
  EXPECT_EQ(error_of(R"({"stat_dir":"/x"})"), "stat_dir: unknown key");
  EXPECT_EQ(error_of("[1,2]"), "(top level): expected an object, got an array");
}

TEST(DaemonConfig, NonLoopbackWithTokenIsAccepted) {
  auto c = daemon::parse_config(R"({"api":{"bind":"0.0.0.0","token":"s3cret"}})");
  ASSERT_TRUE(c) << c.error();
  EXPECT_EQ(c->api.token, "s3cret");
}

TEST(DaemonConfig, InvalidJsonSaysWhere) {
  const std::string e = error_of("{\"log_level\": }");
  EXPECT_NE(e.find("not valid JSON"), std::string::npos) << e;
  EXPECT_NE(e.find("line 1"), std::string::npos) << e;
}

TEST(DaemonConfig, NumberOverflowIsAnErrorNotACrash) {
  const std::string e = error_of(R"({"status_interval_ms": 1e400})");
  EXPECT_NE(e.find("number overflow"), std::string::npos) << e;
}

TEST(DaemonConfig, MissingFileIsAnError) {
  auto c = daemon::load_config("/nonexistent/cavemapd.json");
  ASSERT_FALSE(c);
  EXPECT_NE(c.error().find("/nonexistent/cavemapd.json: cannot open"), std::string::npos);
}

TEST(DaemonConfig, RedactedHidesEverySecretAndKeepsTheRest) {
  const auto j = nlohmann::json::parse(R"({
    "api": {"bind": "0.0.0.0", "token": "s3cret", "port": 4730},
    "devices": {"gps": {"link": "tcp", "gpsd_password": "pw", "path": "/dev/x"}},
    "extra": [{"client_secret": "x"}, {"api_token": 5}],
    "map": {"resolution_m": 0.1}
  })");
  const auto r = daemon::redacted(j);
  EXPECT_EQ(r["api"]["token"], "<redacted>");
  EXPECT_EQ(r["devices"]["gps"]["gpsd_password"], "<redacted>");
  EXPECT_EQ(r["extra"][0]["client_secret"], "<redacted>");
  EXPECT_EQ(r["extra"][1]["api_token"], "<redacted>");
  EXPECT_EQ(r["api"]["port"], 4730);
  EXPECT_EQ(r["devices"]["gps"]["path"], "/dev/x");
  EXPECT_EQ(r["map"], j["map"]);
  EXPECT_EQ(r.dump().find("s3cret"), std::string::npos);
}

// Only a regular file of at most 1 MiB is read; anything else is refused before reading, saying
// what it is. None of these may hang or grow without bound.
TEST(DaemonConfig, OnlyASmallRegularFileIsRead) {
  test::TempDir dir;
  const auto error = [](const std::filesystem::path& p) {
    const auto c = daemon::load_config(p);
    return c ? std::string() : c.error();
  };
  EXPECT_NE(error("/dev/zero").find("/dev/zero: is a character device, not a regular file"),
            std::string::npos)
      << error("/dev/zero");
  EXPECT_NE(error(dir.path()).find("is a directory, not a configuration file"), std::string::npos);
  const auto fifo = dir / "fifo";
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
  EXPECT_NE(error(fifo).find("is a FIFO (named pipe), not a regular file"), std::string::npos);
  const auto big = dir / "big.json";
  {
    std::ofstream out(big);
    out << "{\"log_level\": \"info\"" << std::string(daemon::kMaxConfigBytes, ' ') << "}";
  }
  EXPECT_NE(error(big).find("a configuration file is at most 1048576 bytes"), std::string::npos)
      << error(big);
  const auto ok = dir / "ok.json";
  std::ofstream(ok) << "{\"log_level\": \"debug\"}";
  EXPECT_TRUE(daemon::load_config(ok));
  // Through a symlink to a regular file: fine.
  std::filesystem::create_symlink(ok, dir / "link.json");
  EXPECT_TRUE(daemon::load_config(dir / "link.json"));
}

// A syntax error quotes a few characters, never the rest of the file.
TEST(DaemonConfig, ParseErrorsQuoteOnlyAShortExcerpt) {
  const std::string secret = "hunter2-the-old-token";
  const std::string text = "{ \"log_level\": \"info\",\n  /* \"api\": {\"token\": \"" + secret +
                           "\"}\n" + std::string(2000, 'x') + "\n}";
  const std::string e = error_of(text);
  EXPECT_NE(e.find("not valid JSON"), std::string::npos) << e;
  EXPECT_EQ(e.find(secret), std::string::npos) << e;
  EXPECT_LT(e.size(), 200u) << e;
  EXPECT_NE(e.find("...'"), std::string::npos) << e;
  // An unterminated string: the same.
  const std::string s = error_of("{\"state_dir\": \"/var/lib/" + std::string(5000, 'a'));
  EXPECT_LT(s.size(), 200u) << s;
}
