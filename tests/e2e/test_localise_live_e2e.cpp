// The localisation filter live in cavemapd (localise.live.enabled), end to end: the first two
// stations of the short pool survey at kSpeed through the four simulated devices into a real
// cavemapd, the filter between the pose estimator and the map.
//
// What it holds to: STATUS has the filter's section (particles, correction, spread, what waits);
// every ray the pose estimator placed reaches the map (none lost in the filter); the corrected
// pose is logged on /pose/corrected beside /pose, stays within the prior's reach of the raw one
// and near the truth; the map is made of the corrected rays, so `cavemap map` rebuilds it from
// the log's /map/rays cell for cell; SIGTERM stops the daemon with the filter running.
//
// The filter does not yet correct the pose better than the estimator alone (docs/localisation.md,
// "Figures"), so the bound on its error is a regression bound, not the target.

#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include <fmt/format.h>

#include "cavemap/protocol/acqlog/channel_layout.hpp"
#include "cavemap/sim/world/survey.hpp"
#include "cavemap/sim/world/survey_run.hpp"
#include "daemon_process.hpp"
#include "map_contents.hpp"
#include "mcap_check.hpp"
#include "survey_daemon.hpp"
#include "test_support.hpp"

using namespace cavemap;
namespace sw = sim::world;
namespace fs = std::filesystem;
using namespace std::chrono_literals;

namespace {

constexpr double kSpeed = 8.0;
// 12 particles at 8x cost what 100 cost at 1x, the load the filter must carry live
// (docs/localisation.md). It may halve its particles once or twice (a pool station whose pings
// all carve the whole fan, a busy machine), down to kMinParticles, and must not switch off.
// Under AddressSanitizer the filter is several times slower and may fall behind the survey at
// 8x: it then halves its particles or switches off, which this test also holds to (every ray
// still reaches the map).
constexpr int kParticles = test::kAddressSanitized ? 4 : 12;
constexpr int kMinParticles = 3;
constexpr bool kMustKeepUp = !test::kAddressSanitized;

struct TrackSample {
  double t_s = 0.0;  // survey time
  double x = 0.0, y = 0.0;
  double spread_m = 0.0;
};

std::vector<TrackSample> track(const test::LogContents& log, std::string_view topic,
                               const test::SurveyDaemon& sd) {
  std::vector<TrackSample> out;
  const auto it = log.topics.find(std::string(topic));
  if (it == log.topics.end()) return out;
  for (const test::LoggedPiece& p : it->second) {
    const auto j = nlohmann::json::parse(p.bytes.begin(), p.bytes.end(), nullptr, false);
    if (!j.is_object()) continue;
    out.push_back({sd.survey_time(static_cast<double>(p.utc_ns) * 1e-9), j["x"].get<double>(),
                   j["y"].get<double>(), j.value("spread_horizontal_m", 0.0)});
  }
  return out;
}

}  // namespace

TEST(LocaliseLiveE2e, TheFilterCorrectsEveryRayLiveAndTheMapIsTheCorrectedRays) {
  test::SurveyDaemon sd;
  sw::SurveyRunOptions o;
  o.world = "pool";
  o.survey = "short";
  o.speed = kSpeed;
  o.seed = 1;
  ASSERT_EQ(sd.set_up(o,
                      [](nlohmann::json& config) {
                        config["localise"] = {
                            {"particles", kParticles},
                            {"live", {{"enabled", true}, {"min_particles", kMinParticles}}}};
                      }),
            "");
  test::DaemonProcess& d = sd.daemon;
  const sw::Survey& survey = sd.survey();
  const double end_s = sd.end_s;
  auto client = d.connect();
  ASSERT_TRUE(client) << d.output();
  sd.play();

  // Until the second station's scan is over, in survey time; STATUS every second.
  nlohmann::json status;
  const auto deadline = std::chrono::steady_clock::now() +
                        std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                            std::chrono::duration<double>(end_s / kSpeed + 5.0));
  while (std::chrono::steady_clock::now() < deadline) {
    std::this_thread::sleep_for(1s);
    auto s = client->request({{"cmd", "status"}}, "STATUS");
    if (s) status = *s;
  }
  sd.stop_devices();
  // Once the devices are quiet the filter catches up: what it was handed, it handed on.
  nlohmann::json settled;
  for (int i = 0; i < 50; ++i) {
    auto s = client->request({{"cmd", "status"}}, "STATUS");
    ASSERT_TRUE(s) << d.output();
    settled = *s;
    const auto& rays = settled["localise"]["rays"];
    if (rays["waiting"] == 0 && rays["submitted"] == rays["delivered"]) break;
    std::this_thread::sleep_for(100ms);
  }
  // `cavemap status` shows the filter on a line of its own.
  const std::string table =
      test::run_cavemap({"status", "--port", std::to_string(d.port())}, d.dir() / "status.out");
  EXPECT_NE(table.find("localise: "), std::string::npos) << table;
  EXPECT_NE(table.find(fmt::format("of {} particles", kParticles)), std::string::npos) << table;
  EXPECT_EQ(d.stop(30s), std::optional<int>(0)) << d.output();

  ASSERT_TRUE(status.contains("localise")) << status.dump();
  const nlohmann::json& loc = settled["localise"];
  std::printf("STATUS localise: %s\n", loc.dump().c_str());
  if (kMustKeepUp) {
    EXPECT_NE(loc["state"], "off") << "the filter kept up with the pool at 8x";
  }
  EXPECT_EQ(loc["configured_particles"], kParticles);
  EXPECT_GT(loc["rays"]["submitted"].get<std::uint64_t>(), 500u);
  EXPECT_EQ(loc["rays"]["delivered"], loc["rays"]["submitted"]);
  if (kMustKeepUp) {
    EXPECT_GT(loc["rays"]["weighed"].get<std::uint64_t>(), 100u);
  } else if (loc["state"] == "off") {
    // Fell behind and switched off (the sanitized build): it said so and went on.
    EXPECT_GE(loc["degradations"].get<std::uint64_t>(), 1u);
  }
  ASSERT_TRUE(loc.contains("spread")) << loc.dump();
  EXPECT_GT(loc["spread"]["horizontal_m"].get<double>(), 0.0);
  EXPECT_TRUE(std::isfinite(loc["correction"]["x"].get<double>()));
  // Every ray placed went through the filter, and every one reached the map's road.
  EXPECT_EQ(settled["rays"]["rays"], loc["rays"]["submitted"]) << settled["rays"].dump();

  const std::vector<fs::path> logs = test::log_files(d.state_dir() / "logs");
  ASSERT_EQ(logs.size(), 1u);
  const test::LogContents log = test::read_log(logs.front());
  const std::vector<TrackSample> raw = track(log, protocol::acqlog::kPoseTopic, sd);
  const std::vector<TrackSample> corrected = track(log, protocol::acqlog::kCorrectedPoseTopic, sd);
  ASSERT_GT(corrected.size(), 50u) << "five a second of ping time";
  // The corrected track against the truth, and its distance from the raw one.
  double sum2 = 0.0, raw_sum2 = 0.0, max_shift = 0.0;
  std::size_t n = 0;
  for (const TrackSample& c : corrected) {
    if (c.t_s < 0.0 || c.t_s >= end_s) continue;
    const sw::SurveyState truth = survey.at(c.t_s);
    sum2 += std::pow(c.x - truth.rov.position.x, 2) + std::pow(c.y - truth.rov.position.y, 2);
    ++n;
  }
  EXPECT_GT(corrected.back().spread_m, 0.0) << "the particles spread over the prior";
  for (const TrackSample& r : raw) {
    if (r.t_s < 0.0 || r.t_s >= end_s) continue;
    const sw::SurveyState truth = survey.at(r.t_s);
    raw_sum2 += std::pow(r.x - truth.rov.position.x, 2) + std::pow(r.y - truth.rov.position.y, 2);
  }
  // The two tracks are written at the same pings (the same throttle on ping time).
  EXPECT_EQ(raw.size(), corrected.size());
  for (std::size_t i = 0; i < std::min(raw.size(), corrected.size()); ++i) {
    max_shift =
        std::max(max_shift, std::hypot(corrected[i].x - raw[i].x, corrected[i].y - raw[i].y));
  }
  ASSERT_GT(n, 50u);
  const double rms = std::sqrt(sum2 / static_cast<double>(n));
  const double raw_rms = std::sqrt(raw_sum2 / static_cast<double>(n));
  std::printf("corrected horizontal RMS %.3f m (raw %.3f m), largest correction %.3f m\n", rms,
              raw_rms, max_shift);
  // Regression bounds, not the target: the filter makes the pool's pose worse today. Measured
  // here 0.32 to 0.76 m RMS against the raw 0.12 m with the prior's correlation times at wall
  // clock, and 0.83 and 1.29 m (corrections up to 2.57 m) since the generated configuration
  // divides them by the speed, as it must (docs/localisation.md, "Live, in cavemapd"); the
  // offline bench 0.42 m at ten particles. A correction that ran away from the prior (metres a
  // ping, tens of metres in all) would break them.
  EXPECT_LE(rms, 2.0);
  EXPECT_LE(max_shift, 4.0);

  // The map is the corrected rays': rebuilt from the log's /map/rays it is the daemon's.
  const fs::path offline = d.dir() / "offline.cvm";
  const std::string out =
      test::run_cavemap({"map", logs.front().string(), "--config",
                         (d.dir() / "cavemapd.json").string(), "-o", offline.string()},
                        d.dir() / "map.out");
  ASSERT_TRUE(fs::exists(offline)) << out;
  test::expect_same_map(test::read_map(d.state_dir() / "map.cvm"), test::read_map(offline));

  // The same log re-placed offline by the scan graph (docs/localisation.md, "The scan graph"):
  // its pairs match, every ray gets a corrected pose within a metre of its raw one, and the
  // track is no worse than the raw one (the pool's target; measured 0.091 m against 0.125 m).
  // Its prior's correlation time at the survey's speed, as the generated configuration sets it
  // (the section above replaced the generated one).
  nlohmann::json graph_config = nlohmann::json::parse(test::read_file(d.dir() / "cavemapd.json"));
  graph_config["localise"] = {{"method", "scan_graph"}, {"horizontal_tau_s", 60.0 / kSpeed}};
  const fs::path graph_json = d.dir() / "graph.json";
  std::ofstream(graph_json) << graph_config.dump();
  const fs::path graph_csv = d.dir() / "graph.csv";
  const std::string graph_out = test::run_cavemap(
      {"map", logs.front().string(), "--localise", "--config", graph_json.string(), "--track",
       graph_csv.string(), "-o", (d.dir() / "graph.cvm").string()},
      d.dir() / "graph.out");
  ASSERT_TRUE(fs::exists(d.dir() / "graph.cvm")) << graph_out;
  EXPECT_GT(test::scan_graph_pairs_matched(graph_out), 0) << graph_out;
  double graph_sum2 = 0.0, graph_raw_sum2 = 0.0;
  std::size_t rows = 0;
  std::istringstream csv(test::read_file(graph_csv));
  std::string line;
  std::getline(csv, line);  // the header
  while (std::getline(csv, line)) {
    std::vector<double> v;
    std::istringstream fields(line);
    for (std::string f; std::getline(fields, f, ',');) v.push_back(std::stod(f));
    ASSERT_EQ(v.size(), 12u) << line;
    const double t_s = sd.survey_time(v[0] * 1e-9);
    if (t_s < 0.0 || t_s >= end_s) continue;
    const sw::SurveyState truth = survey.at(t_s);
    graph_raw_sum2 +=
        std::pow(v[1] - truth.rov.position.x, 2) + std::pow(v[2] - truth.rov.position.y, 2);
    graph_sum2 +=
        std::pow(v[5] - truth.rov.position.x, 2) + std::pow(v[6] - truth.rov.position.y, 2);
    EXPECT_LT(std::hypot(v[5] - v[1], v[6] - v[2]), 1.0) << line;
    ++rows;
  }
  ASSERT_GT(rows, 500u);
  const double graph_rms = std::sqrt(graph_sum2 / static_cast<double>(rows));
  const double graph_raw_rms = std::sqrt(graph_raw_sum2 / static_cast<double>(rows));
  std::printf("scan graph offline: horizontal RMS %.3f m (raw %.3f m) over %zu rays\n%s", graph_rms,
              graph_raw_rms, rows, graph_out.c_str());
  EXPECT_LE(graph_rms, graph_raw_rms + 0.02);
}
