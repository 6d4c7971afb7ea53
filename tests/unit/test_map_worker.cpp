// cavemapd's map worker: pings from the bus placed with the fixed pose and integrated on the
// writer thread, the bounded queue and its drop count, snapshots for readers, saving, and
// continuing after a restart (including from a damaged file).
#include <filesystem>
#include <fstream>

#include <gtest/gtest.h>
#include <boost/asio/io_context.hpp>

#include "cavemap/daemon/api_server.hpp"
#include "cavemap/daemon/config.hpp"
#include "cavemap/daemon/map_worker.hpp"
#include "cavemap/daemon/watch_hub.hpp"
#include "cavemap/drivers/bus.hpp"
#include "cavemap/drivers/raw_sink.hpp"
#include "cavemap/mapping/map_file.hpp"
#include "map_workload.hpp"
#include "test_support.hpp"

namespace cavemap::daemon {
namespace {

using namespace std::chrono_literals;

struct Harness {
  explicit Harness(const std::filesystem::path& state_dir) {
    config.state_dir = state_dir;
    config.map.save_interval = std::chrono::seconds(3600);
    config.map.publish_interval = std::chrono::milliseconds(20);
    api = std::make_unique<ApiServer>(io, config.api, nlohmann::json::object());
    watch = std::make_unique<WatchHub>(*api);
    context = std::make_unique<AppContext>(
        AppContext{io, config, bus, raw_sink, *api, *watch, [](std::string_view) {}, nullptr});
  }
  boost::asio::io_context io;
  DaemonConfig config;
  drivers::Bus bus;
  drivers::FanoutRawSink raw_sink;
  std::unique_ptr<ApiServer> api;
  std::unique_ptr<WatchHub> watch;
  std::unique_ptr<AppContext> context;
};

std::vector<test::Sweep> small_survey() {
  test::SurveyOptions o;
  o.stations = 1;
  o.horizontal = false;
  o.pings_per_sweep = 40;
  return test::make_survey(o);
}

// Waits, running the loop, until the worker has integrated n rays and published them.
bool integrated(Harness& h, MapWorker& w, std::uint64_t n) {
  return test::run_until(
      h.io,
      [&] {
        const auto s = w.stats();
        return s.rays_integrated >= n && w.snapshot() && w.snapshot()->stats().bricks > 0 &&
               s.queue_length == 0;
      },
      10s);
}

TEST(MapWorker, IntegratesPingsFromTheBusWithTheFixedPose) {
  test::TempDir dir;
  Harness h(dir.path());
  const auto survey = small_survey();
  h.config.map.fixed_pose = survey[0].pose;
  MapWorker worker(*h.context);
  worker.start();
  for (const auto& ping : survey[0].pings) h.bus.publish("sonar", ping);
  ASSERT_TRUE(integrated(h, worker, survey[0].pings.size()));
  // The same rays through the same beam model give the same map the worker built.
  mapping::OctreeMap expected(h.config.map.map_params());
  const mapping::BeamModel model(h.config.map.beam, expected.scale(), expected.resolution());
  for (const auto& ray : survey[0].rays) model.integrate_into(ray, expected);
  ASSERT_TRUE(test::run_until(
      h.io,
      [&] {
        return worker.snapshot()->stats(true).known_cells == expected.stats(true).known_cells;
      },
      5s));
  const auto snap = worker.snapshot();
  expected.for_each_brick([&](const mapping::BrickView<mapping::kDefaultBrickLog2>& b) {
    for (int i = 0; i < mapping::OctreeMap::kBrickCells; ++i) {
      const auto k = mapping::OctreeMap::Geometry::cell_at(b.key, i);
      ASSERT_EQ(snap->get(k), b.cells[i]);
    }
  });
  const auto status = worker.status();
  ASSERT_TRUE(status);
  EXPECT_EQ((*status)["state"], "running");
  EXPECT_EQ((*status)["rays"]["integrated"], survey[0].pings.size());
  EXPECT_EQ((*status)["rays"]["dropped"], 0);
  EXPECT_GT((*status)["bricks"].get<int>(), 0);
  EXPECT_GT((*status)["cell_updates"].get<int>(), 0);
  // Other records on the bus are ignored; a ping with no bins is counted, not integrated.
  protocol::SonarPing empty;
  h.bus.publish("sonar", empty);
  EXPECT_EQ(worker.stats().rays_rejected, 1u);
  worker.stop();
  EXPECT_EQ(worker.stats().state, "stopped");
}

TEST(MapWorker, AFullQueueDropsAndCounts) {
  test::TempDir dir;
  Harness h(dir.path());
  h.config.map.queue_rays = 16;
  MapWorker worker(*h.context, h.config.map, nullptr);
  // Not started: nothing drains the queue, so exactly the capacity is accepted.
  const auto survey = small_survey();
  int accepted = 0;
  for (const auto& ray : survey[0].rays) accepted += worker.submit(ray) ? 1 : 0;
  EXPECT_EQ(accepted, 16);
  EXPECT_EQ(worker.stats().rays_dropped, survey[0].rays.size() - 16);
  EXPECT_EQ(worker.stats().queue_length, 16u);
  // Started, it integrates what was queued.
  worker.start();
  ASSERT_TRUE(integrated(h, worker, 16));
  EXPECT_EQ((*worker.status())["rays"]["dropped"], survey[0].rays.size() - 16);
}

TEST(MapWorker, SavesOnStopAndARestartContinues) {
  test::TempDir dir;
  const auto survey = small_survey();
  std::uint64_t version = 0, cells = 0;
  {
    Harness h(dir.path());
    MapWorker worker(*h.context, h.config.map, nullptr);
    worker.start();
    for (std::size_t i = 0; i < 20; ++i) worker.submit(survey[0].rays[i]);
    ASSERT_TRUE(integrated(h, worker, 20));
    worker.stop();
    ASSERT_TRUE(std::filesystem::exists(worker.file()));
    EXPECT_EQ(worker.stats().saves, 1u);
    version = worker.snapshot()->version();
    cells = worker.snapshot()->stats(true).known_cells;
    auto header = mapping::read_map_header(worker.file());
    ASSERT_TRUE(header) << header.error();
    EXPECT_EQ(header->version, version);
  }
  {
    Harness h(dir.path());
    MapWorker worker(*h.context, h.config.map, nullptr);
    worker.start();
    ASSERT_TRUE(test::run_until(
        h.io, [&] { return worker.stats().state == "running"; }, 10s));
    EXPECT_EQ(worker.stats().loaded_from, worker.file().string());
    EXPECT_EQ(worker.snapshot()->stats(true).known_cells, cells);
    EXPECT_GT(worker.snapshot()->version(), version);  // versions go on, never back
    for (std::size_t i = 20; i < survey[0].rays.size(); ++i) worker.submit(survey[0].rays[i]);
    ASSERT_TRUE(integrated(h, worker, survey[0].rays.size() - 20));
    worker.stop();
    // The earlier save is kept beside the new one.
    EXPECT_TRUE(std::filesystem::exists(worker.file().string() + ".prev"));
  }
  // The two runs together equal one uninterrupted run.
  mapping::OctreeMap expected;
  const mapping::BeamModel model(mapping::MapConfig{}.beam, expected.scale(),
                                 expected.resolution());
  for (const auto& ray : survey[0].rays) model.integrate_into(ray, expected);
  auto saved = mapping::load_map<mapping::kDefaultBrickLog2>(dir / "map.cvm");
  ASSERT_TRUE(saved) << saved.error();
  EXPECT_EQ(mapping::encode_map(saved->snapshot()).size() > 0, true);
  std::uint64_t differ = 0;
  expected.for_each_brick([&](const mapping::BrickView<mapping::kDefaultBrickLog2>& b) {
    for (int i = 0; i < mapping::OctreeMap::kBrickCells; ++i) {
      differ += saved->get(mapping::OctreeMap::Geometry::cell_at(b.key, i)) != b.cells[i];
    }
  });
  EXPECT_EQ(differ, 0u);
}

TEST(MapWorker, ADamagedSaveIsMovedAsideAndThePreviousOneUsed) {
  test::TempDir dir;
  const auto survey = small_survey();
  {
    Harness h(dir.path());
    MapWorker worker(*h.context, h.config.map, nullptr);
    worker.start();
    worker.submit(survey[0].rays[0]);
    ASSERT_TRUE(integrated(h, worker, 1));
    worker.stop();
  }
  // A good .prev, and a truncated newest file.
  std::filesystem::copy_file(dir / "map.cvm", dir / "map.cvm.prev");
  std::filesystem::resize_file(dir / "map.cvm", 50);
  Harness h(dir.path());
  MapWorker worker(*h.context, h.config.map, nullptr);
  worker.start();
  ASSERT_TRUE(test::run_until(
      h.io, [&] { return worker.stats().state == "running"; }, 10s));
  const auto s = worker.stats();
  EXPECT_NE(s.load_error.find("truncated"), std::string::npos) << s.load_error;
  EXPECT_EQ(s.loaded_from, (dir / "map.cvm.prev").string());
  EXPECT_GT(worker.snapshot()->stats().bricks, 0u);
  bool moved_aside = false;
  for (const auto& e : std::filesystem::directory_iterator(dir.path())) {
    moved_aside = moved_aside || e.path().filename().string().starts_with("map.cvm.corrupt-");
  }
  EXPECT_TRUE(moved_aside);
  worker.stop();
}

TEST(MapWorker, PeriodicSavesAndASaveErrorIsReported) {
  test::TempDir dir;
  Harness h(dir.path());
  h.config.map.save_interval = std::chrono::seconds(1);
  MapWorker worker(*h.context, h.config.map, nullptr);
  worker.start();
  worker.submit(small_survey()[0].rays[0]);
  ASSERT_TRUE(test::run_until(
      h.io, [&] { return worker.stats().saves >= 1; }, 10s));
  EXPECT_TRUE(std::filesystem::exists(worker.file()));
  EXPECT_TRUE((*worker.status())["last_save"].is_object());
  worker.stop();

  // A state directory that is a file: the save fails, is reported, and mapping goes on.
  std::ofstream(dir / "blocked") << "x";
  Harness b(dir / "blocked");
  MapWorker blocked(*b.context, b.config.map, nullptr);
  blocked.start();
  blocked.submit(small_survey()[0].rays[0]);
  ASSERT_TRUE(integrated(b, blocked, 1));
  blocked.stop();
  EXPECT_FALSE(blocked.stats().last_save_error.empty());
  EXPECT_FALSE((*blocked.status())["save_error"].is_null());
  EXPECT_EQ(blocked.stats().rays_integrated, 1u);
}

TEST(MapWorker, TheSampleConfigShowsTheDefaults) {
  auto c = load_config(test::source_dir() / "systemd/cavemapd.sample.json");
  ASSERT_TRUE(c) << c.error();
  EXPECT_TRUE(c->map == mapping::MapConfig{});
  EXPECT_EQ(c->map.map_params().scale, mapping::LogOddsScale{});
}

TEST(MapWorker, DaemonConfigHasAMapSection) {
  auto c = parse_config(R"({"map": {"resolution_m": 0.05, "beam": {"model": "laser",
      "inverse_model": [[0, 0.3], [255, 0.8]]}, "fixed_pose": {"heading_deg": 90},
      "anchor": {"lat_deg": 36.08, "lon_deg": 14.24}}})");
  ASSERT_TRUE(c) << c.error();
  EXPECT_EQ(c->map.resolution_m, 0.05);
  EXPECT_EQ(c->map.beam.shape, mapping::BeamShape::laser);
  EXPECT_EQ(c->map.beam.inverse_model.size(), 2u);
  EXPECT_EQ(c->map.fixed_pose.heading_deg, 90.0);
  ASSERT_TRUE(c->map.anchor);
  EXPECT_EQ(c->map.anchor->lat_deg, 36.08);
  const auto bad = [](std::string_view text) {
    auto r = parse_config(text);
    return r ? std::string() : r.error();
  };
  EXPECT_NE(bad(R"({"map": {"resolution_m": 0}})").find("map.resolution_m"), std::string::npos);
  EXPECT_NE(bad(R"({"map": {"bogus": 1}})").find("map.bogus: unknown key"), std::string::npos);
  EXPECT_NE(bad(R"({"map": {"beam": {"inverse_model": [[0, 1.0]]}}})").find("strictly between"),
            std::string::npos);
  EXPECT_NE(bad(R"({"map": {"beam": {"inverse_model": [[0]]}}})").find("map.beam.inverse_model"),
            std::string::npos);
  EXPECT_NE(bad(R"({"map": {"file": "../escape.cvm"}})").find("plain file name"),
            std::string::npos);
  EXPECT_NE(bad(R"({"map": {"anchor": {"lat_deg": 10}}})").find("lon_deg"), std::string::npos);
  EXPECT_NE(bad(R"({"map": {"beam": {"after_first_hit": "maybe"}}})").find("after_first_hit"),
            std::string::npos);
}

}  // namespace
}  // namespace cavemap::daemon
