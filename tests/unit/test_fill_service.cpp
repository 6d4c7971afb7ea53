// The API's fill request, in process: a real ApiServer on loopback with its loop on a thread, a
// FillService on a fixed snapshot, real TCP clients. The fill runs off the loop, writes the fill
// layer into the state directory under a name of its own, and replies to the client that asked.
#include <gtest/gtest.h>

#include <fstream>
#include <future>
#include <thread>
#include <utility>

#include <boost/asio/executor_work_guard.hpp>
#include <boost/asio/post.hpp>

#include "api_test_client.hpp"
#include "cavemap/daemon/api_server.hpp"
#include "cavemap/daemon/config.hpp"
#include "cavemap/daemon/fill_service.hpp"
#include "cavemap/daemon/watch_hub.hpp"
#include "cavemap/drivers/bus.hpp"
#include "cavemap/drivers/raw_sink.hpp"
#include "cavemap/mapping/map_file.hpp"
#include "daemon_core.hpp"
#include "fill_worlds.hpp"
#include "test_support.hpp"

namespace cavemap::daemon {
namespace {

using namespace std::chrono_literals;

struct Fill : testing::Test, test::DaemonCore {
  test::TempDir dir;
  std::unique_ptr<FillService> service;
  std::shared_ptr<const mapping::MapSnapshot> snapshot;  // what the "map worker" publishes
  std::mutex snapshot_mutex;

  void start(std::size_t keep_files = 5) {
    config.state_dir = dir.path();
    config.api.port = 0;
    config.map.fill.direction_source = mapping::DirectionSource::given;
    config.map.fill_keep_files = keep_files;
    make_context();
    service = std::make_unique<FillService>(*context, config.map, [this] {
      std::lock_guard lock(snapshot_mutex);
      return snapshot;
    });
    service->start();
    run_loop();
  }
  void TearDown() override {
    if (!loop.joinable()) return;
    on_loop([this] {
      service->stop();
      api->stop();
      return 0;
    });
    stop_loop();
  }
  void publish(const test::TunnelWorld& w) {
    test::SyntheticSurvey s = test::survey(w, {});
    std::lock_guard lock(snapshot_mutex);
    snapshot = std::make_shared<const mapping::MapSnapshot>(s.measured.snapshot());
  }
  test::ApiTestClient client() {
    const unsigned port = on_loop([this] { return unsigned{api->bound_port()}; });
    auto c = test::ApiTestClient::connect(port, 5s);
    EXPECT_TRUE(c);
    EXPECT_TRUE(c->read_json());  // greeting
    return std::move(*c);
  }
  std::vector<std::string> fill_files() const {
    std::vector<std::string> names;
    for (const auto& e : std::filesystem::directory_iterator(dir.path())) {
      const std::string n = e.path().filename().string();
      if (n != "fill-notes.cvm") names.push_back(n);
    }
    std::sort(names.begin(), names.end());
    return names;
  }
};

TEST_F(Fill, NoMapYetIsAnError) {
  start();
  auto c = client();
  auto r = c.request({{"cmd", "fill"}}, "ERROR");
  ASSERT_TRUE(r);
  EXPECT_NE((*r)["message"].get<std::string>().find("no map yet"), std::string::npos);
}

TEST_F(Fill, WritesTheFillLayerIntoTheStateDirectory) {
  start();
  publish(test::corridor(12, 3, 2));
  const std::vector<std::uint8_t> before = mapping::encode_map(*snapshot);
  auto c = client();
  auto r = c.request({{"cmd", "fill"}}, "FILL");
  ASSERT_TRUE(r);
  const std::string file = (*r)["file"];
  EXPECT_TRUE(file.starts_with("fill-") && file.ends_with(".cvm")) << file;
  EXPECT_EQ(file.find('/'), std::string::npos);
  EXPECT_GT((*r)["cells_filled"].get<std::uint64_t>(), 1000U);
  EXPECT_EQ((*r)["map_version"], snapshot->version());
  EXPECT_EQ((*r)["params"]["direction"], nlohmann::json({0.0, 1.0, 0.0}));
  auto layer = mapping::load_map<mapping::kDefaultBrickLog2>(dir.path() / file);
  ASSERT_TRUE(layer) << layer.error();
  EXPECT_EQ(layer->stats(true).known_cells, (*r)["cells_filled"].get<std::uint64_t>());
  EXPECT_EQ(mapping::encode_map(*snapshot), before) << "the live map's snapshot is untouched";
  const auto status = on_loop([this] { return *service->status(); });
  EXPECT_EQ(status["runs"], 1);
  EXPECT_EQ(status["last_file"], file);
  EXPECT_EQ(status["state"], "idle");
}

TEST_F(Fill, RequestParamsOverrideTheConfigAndAreChecked) {
  start();
  publish(test::corridor(12, 3, 2));
  auto c = client();
  auto r = c.request({{"cmd", "fill"}, {"params", {{"interpolation", "confidence"}}}}, "FILL");
  ASSERT_TRUE(r);
  EXPECT_EQ((*r)["params"]["interpolation"], "confidence");
  EXPECT_EQ((*r)["params"]["direction"], nlohmann::json({0.0, 1.0, 0.0}));  // from the config
  for (const auto& [bad, why] : std::vector<std::pair<nlohmann::json, std::string>>{
           {{{"cmd", "fill"}, {"params", {{"threshold", 2}}}}, "params.threshold"},
           {{{"cmd", "fill"}, {"params", {{"direction", "track"}}}}, "params.direction"},
           {{{"cmd", "fill"}, {"params", {{"nonsense", 1}}}}, "nonsense"},
           {{{"cmd", "fill"}, {"params", 5}}, "object"},
           {{{"cmd", "fill"}, {"file", "/etc/passwd"}}, "unknown argument \"file\""}}) {
    auto e = c.request(bad, "ERROR");
    ASSERT_TRUE(e) << bad.dump();
    EXPECT_NE((*e)["message"].get<std::string>().find(why), std::string::npos) << (*e).dump();
  }
}

TEST_F(Fill, OneAtATimeAndOldFilesPruned) {
  start(2);
  publish(test::corridor(40, 6, 5));
  auto c = client();
  // Two requests in one write: the second arrives while the first fill runs.
  ASSERT_TRUE(c.send_line(R"({"cmd":"fill"})"
                          "\n"
                          R"({"cmd":"fill"})"));
  std::optional<nlohmann::json> busy, done;
  for (int i = 0; i < 2; ++i) {
    auto r = c.read_json(30s);
    ASSERT_TRUE(r);
    ((*r)["class"] == "ERROR" ? busy : done) = r;
  }
  ASSERT_TRUE(busy && done);
  EXPECT_NE((*busy)["message"].get<std::string>().find("already running"), std::string::npos);
  // Three more: only the newest two files stay (the same second and version: counters).
  std::ofstream(dir.path() / "fill-notes.cvm") << "mine";
  std::vector<std::string> last_two;
  for (int i = 0; i < 3; ++i) {
    auto r = c.request({{"cmd", "fill"}}, "FILL");
    ASSERT_TRUE(r);
    last_two.push_back((*r)["file"]);
    if (last_two.size() > 2) last_two.erase(last_two.begin());
  }
  const auto names = fill_files();
  ASSERT_EQ(names.size(), 2U) << names.front() << " " << names.back();
  // The newest two: the last two replies' files.
  EXPECT_TRUE(std::find(names.begin(), names.end(), last_two[0]) != names.end()) << last_two[0];
  EXPECT_TRUE(std::find(names.begin(), names.end(), last_two[1]) != names.end())
      << last_two[1] << " in " << names[0] << " " << names[1];
  // A file the service did not write is never pruned.
  EXPECT_TRUE(std::filesystem::exists(dir.path() / "fill-notes.cvm"));
}

// The fill is caught after its first layer: the service's progress observer holds it there
// until stop() has raised the cancel flag (or 20 s pass). From then on only the flag can end
// it: with cancellation broken the fill goes on through its remaining layers, writes its file
// and counts a success, and every assertion below the stop fails.
TEST_F(Fill, StopCancelsARunningFill) {
  start();
  publish(test::corridor(60, 8, 6));
  std::promise<double> first_layer;
  bool reported = false;  // the filling thread's own
  on_loop([&] {
    service->set_progress_observer([&](double fraction) {
      if (std::exchange(reported, true)) return;
      first_layer.set_value(fraction);
      const auto deadline = std::chrono::steady_clock::now() + 20s;
      while (!service->cancelling() && std::chrono::steady_clock::now() < deadline) {
        std::this_thread::sleep_for(1ms);
      }
    });
    return 0;
  });
  auto c = client();
  ASSERT_TRUE(c.send_line(R"({"cmd":"fill"})"));
  auto started = first_layer.get_future();
  ASSERT_EQ(started.wait_for(30s), std::future_status::ready) << "the fill never started";
  EXPECT_LT(started.get(), 1.0) << "the corridor must have layers left after the first";
  EXPECT_TRUE(service->running());
  on_loop([this] {
    service->stop();
    return 0;
  });
  EXPECT_FALSE(service->running());
  EXPECT_TRUE(fill_files().empty()) << "a cancelled fill writes no file: " << fill_files().front();
  const auto status = on_loop([this] { return *service->status(); });
  EXPECT_EQ(status["runs"], 1);
  EXPECT_EQ(status["failures"], 1);
  EXPECT_EQ(status["last_error"], "wall filling cancelled");
  EXPECT_TRUE(status["last_file"].is_null()) << status.dump();
  EXPECT_EQ(status["state"], "idle");
}

}  // namespace
}  // namespace cavemap::daemon

namespace cavemap::daemon {
namespace {

TEST(FillConfigSection, SampleShowsTheDefaultsAndErrorsNameTheKey) {
  auto c = load_config(test::source_dir() / "systemd/cavemapd.sample.json");
  ASSERT_TRUE(c) << c.error();
  EXPECT_EQ(c->map.fill, mapping::FillParams{});
  EXPECT_EQ(c->map.fill_keep_files, 5U);
  auto bad = parse_config(R"({"map":{"fill":{"cutoff_angle_deg":120}}})");
  ASSERT_FALSE(bad);
  EXPECT_NE(bad.error().find("map.fill.cutoff_angle_deg"), std::string::npos) << bad.error();
  bad = parse_config(R"({"map":{"fill":{"keep_files":0}}})");
  ASSERT_FALSE(bad);
  EXPECT_NE(bad.error().find("map.fill.keep_files"), std::string::npos) << bad.error();
  bad = parse_config(R"({"map":{"fill":{"direction":"track"}}})");
  ASSERT_FALSE(bad);
  EXPECT_NE(bad.error().find("map.fill.direction"), std::string::npos) << bad.error();
  bad = parse_config(R"({"map":{"fill":{"treshold":0.8}}})");
  ASSERT_FALSE(bad);
  EXPECT_NE(bad.error().find("treshold"), std::string::npos) << bad.error();
  auto good =
      parse_config(R"({"map":{"fill":{"direction":[1,1,0],"interpolation":"confidence"}}})");
  ASSERT_TRUE(good) << good.error();
  EXPECT_EQ(good->map.fill.direction_source, mapping::DirectionSource::given);
  EXPECT_EQ(good->map.fill.interpolation, mapping::FillInterpolation::confidence);
}

}  // namespace
}  // namespace cavemap::daemon
