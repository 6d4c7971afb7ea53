// cavemapd's map worker and the ray road into it: rays integrated on the writer thread through
// the same builder `cavemap map` uses, the bounded queue and its drop count, snapshots for
// readers, saving, continuing after a restart (including from a damaged file), and the road
// placing pings from the bus at the fixed pose.
#include <filesystem>
#include <fstream>

#include <gtest/gtest.h>
#include <boost/asio/io_context.hpp>

#include "cavemap/daemon/acquisition_log.hpp"
#include "cavemap/daemon/api_server.hpp"
#include "cavemap/daemon/config.hpp"
#include "cavemap/daemon/map_worker.hpp"
#include "cavemap/daemon/ray_road.hpp"
#include "cavemap/daemon/watch_hub.hpp"
#include "cavemap/drivers/bus.hpp"
#include "cavemap/drivers/raw_sink.hpp"
#include "cavemap/mapping/map_builder.hpp"
#include "cavemap/mapping/map_file.hpp"
#include "cavemap/mapping/ping_reader.hpp"
#include "cavemap/mapping/ray_source.hpp"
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
  // More pings than the echo detector's warm-up (64), so that the later ones carry evidence.
  o.pings_per_sweep = 100;
  return test::make_survey(o);
}

// Waits, running the loop, until the worker has integrated n rays and published them.
bool integrated(Harness& h, MapWorker& w, std::uint64_t n) {
  return test::run_until(
      h.io,
      [&] {
        const auto s = w.stats();
        return s.rays_integrated >= n && s.rays_published >= n && w.snapshot() &&
               s.queue_length == 0;
      },
      10s);
}

// The rays of a survey as the ray road hands them over: each with its reading (the echo detector's
// and the wall's slope), in order, so that a map continued across a restart still reads every
// ping the same.
std::vector<mapping::PlacedRay> read_rays(const std::vector<mapping::PlacedRay>& rays) {
  mapping::PingReader reader({}, {});
  std::vector<mapping::PlacedRay> read;
  for (mapping::PlacedRay r : rays) {
    r.reading = reader.read(r);
    read.push_back(std::move(r));
  }
  return read;
}

// The map `cavemap map` builds from the same rays (mapping::MapBuilder, the same sensor model).
mapping::OctreeMap offline_map(const mapping::MapConfig& config,
                               const std::vector<mapping::PlacedRay>& rays) {
  mapping::MapBuilder builder(config);
  for (const auto& ray : rays) builder.add(ray);
  return std::move(builder.finish());
}

// Cells of `expected` that `got` (a map or a snapshot) holds differently.
template <typename Map>
std::uint64_t cells_that_differ(const mapping::OctreeMap& expected, const Map& got) {
  std::uint64_t differ = 0;
  expected.for_each_brick([&](const mapping::BrickView<mapping::kDefaultBrickLog2>& b) {
    for (int i = 0; i < mapping::OctreeMap::kBrickCells; ++i) {
      differ += got.get(mapping::OctreeMap::Geometry::cell_at(b.key, i)) != b.cells[i];
    }
  });
  return differ;
}

TEST(MapWorker, IntegratesSubmittedRaysAsTheOfflineBuilderDoes) {
  test::TempDir dir;
  Harness h(dir.path());
  const auto rays = read_rays(small_survey()[0].rays);
  MapWorker worker(*h.context);
  worker.start();
  for (const auto& ray : rays) worker.submit(ray);
  ASSERT_TRUE(integrated(h, worker, rays.size()));
  const mapping::OctreeMap expected = offline_map(h.config.map, rays);
  ASSERT_TRUE(test::run_until(
      h.io,
      [&] {
        return worker.snapshot()->stats(true).known_cells == expected.stats(true).known_cells;
      },
      5s));
  ASSERT_GT(expected.stats(true).known_cells, 0u);
  EXPECT_EQ(cells_that_differ(expected, *worker.snapshot()), 0u);
  const auto status = worker.status();
  ASSERT_TRUE(status);
  EXPECT_EQ((*status)["state"], "running");
  EXPECT_EQ((*status)["rays"]["integrated"], rays.size());
  EXPECT_EQ((*status)["rays"]["dropped"], 0);
  EXPECT_GT((*status)["bricks"].get<int>(), 0);
  EXPECT_GT((*status)["cell_updates"].get<int>(), 0);
  worker.stop();
  EXPECT_EQ(worker.stats().state, "stopped");
}

TEST(RayRoad, PlacesPingsFromTheBusAtTheFixedPoseReadsThemAndCountsTheUnplaceable) {
  test::TempDir dir;
  Harness h(dir.path());
  const auto survey = small_survey();
  h.config.map.fixed_pose = survey[0].pose;
  AcquisitionLogConfig log_config;
  log_config.enabled = false;
  AcquisitionLog log(*h.context, log_config, LogFileOptions{});
  MapWorker worker(*h.context);
  RayRoad road(*h.context, &worker, log,
               std::make_unique<mapping::FixedPoseRaySource>(h.config.map.fixed_pose));
  std::vector<mapping::PlacedRay> seen;
  road.add_listener([&](const mapping::PlacedRay& r) { seen.push_back(r); });
  worker.start();
  road.start();
  for (const auto& ping : survey[0].pings) h.bus.publish("sonar", ping);
  ASSERT_TRUE(integrated(h, worker, survey[0].pings.size()));
  // Every ping placed where the survey placed it, and read by the fan model's detector.
  ASSERT_EQ(seen.size(), survey[0].rays.size());
  const auto expected_rays = read_rays(survey[0].rays);
  for (std::size_t i = 0; i < seen.size(); ++i) {
    EXPECT_NEAR(seen[i].origin.x, expected_rays[i].origin.x, 1e-9) << i;
    EXPECT_NEAR(seen[i].direction.y, expected_rays[i].direction.y, 1e-9) << i;
    ASSERT_TRUE(seen[i].reading) << i;
    EXPECT_EQ(*seen[i].reading, *expected_rays[i].reading) << i;
  }
  const mapping::OctreeMap expected = offline_map(h.config.map, expected_rays);
  ASSERT_TRUE(test::run_until(
      h.io,
      [&] {
        return worker.snapshot()->stats(true).known_cells == expected.stats(true).known_cells;
      },
      5s));
  EXPECT_EQ(cells_that_differ(expected, *worker.snapshot()), 0u);
  // A ping with no bins is counted, not integrated; other devices' records are ignored.
  h.bus.publish("sonar", protocol::SonarPing{});
  EXPECT_EQ(worker.stats().rays_rejected, 1u);
  const auto status = road.status();
  ASSERT_TRUE(status);
  EXPECT_EQ((*status)["placement"], "fixed_pose");
  EXPECT_EQ((*status)["rays"], survey[0].rays.size());
  EXPECT_EQ((*status)["rejected"], 1);
  EXPECT_EQ((*status)["reading"]["learning"].get<std::uint64_t>(),
            std::min<std::uint64_t>(seen.size(), static_cast<std::uint64_t>(
                                                     mapping::EchoDetectorParams{}.warmup_pings)));
  road.stop();
  worker.stop();
}

TEST(MapWorker, AFullQueueDropsAndCounts) {
  test::TempDir dir;
  Harness h(dir.path());
  h.config.map.queue_rays = 16;
  MapWorker worker(*h.context, h.config.map);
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
  const auto rays = read_rays(small_survey()[0].rays);
  std::uint64_t version = 0, cells = 0;
  const std::size_t split = 80;  // past the detector's warm-up: both runs add evidence
  {
    Harness h(dir.path());
    MapWorker worker(*h.context, h.config.map);
    worker.start();
    for (std::size_t i = 0; i < split; ++i) worker.submit(rays[i]);
    ASSERT_TRUE(integrated(h, worker, split));
    worker.stop();
    ASSERT_TRUE(std::filesystem::exists(worker.file()));
    EXPECT_EQ(worker.stats().saves, 1u);
    version = worker.snapshot()->version();
    cells = worker.snapshot()->stats(true).known_cells;
    ASSERT_GT(cells, 0u);
    auto header = mapping::read_map_header(worker.file());
    ASSERT_TRUE(header) << header.error();
    EXPECT_EQ(header->version, version);
  }
  {
    Harness h(dir.path());
    MapWorker worker(*h.context, h.config.map);
    worker.start();
    ASSERT_TRUE(test::run_until(
        h.io, [&] { return worker.stats().state == "running"; }, 10s));
    EXPECT_EQ(worker.stats().loaded_from, worker.file().string());
    EXPECT_EQ(worker.snapshot()->stats(true).known_cells, cells);
    EXPECT_GT(worker.snapshot()->version(), version);  // versions go on, never back
    for (std::size_t i = split; i < rays.size(); ++i) worker.submit(rays[i]);
    ASSERT_TRUE(integrated(h, worker, rays.size() - split));
    worker.stop();
    // The earlier save is kept beside the new one.
    EXPECT_TRUE(std::filesystem::exists(worker.file().string() + ".prev"));
  }
  // The two runs together equal one uninterrupted run.
  auto saved = mapping::load_map<mapping::kDefaultBrickLog2>(dir / "map.cvm");
  ASSERT_TRUE(saved) << saved.error();
  EXPECT_EQ(cells_that_differ(offline_map(mapping::MapConfig{}, rays), *saved), 0u);
}

TEST(MapWorker, ADamagedSaveIsMovedAsideAndThePreviousOneUsed) {
  test::TempDir dir;
  const auto survey = small_survey();
  {
    Harness h(dir.path());
    MapWorker worker(*h.context, h.config.map);
    worker.start();
    worker.submit(read_rays(survey[0].rays).back());  // a ray with evidence
    ASSERT_TRUE(integrated(h, worker, 1));
    ASSERT_GT(worker.snapshot()->stats().bricks, 0u);
    worker.stop();
  }
  // A good .prev, and a truncated newest file.
  std::filesystem::copy_file(dir / "map.cvm", dir / "map.cvm.prev");
  std::filesystem::resize_file(dir / "map.cvm", 50);
  Harness h(dir.path());
  MapWorker worker(*h.context, h.config.map);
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
  MapWorker worker(*h.context, h.config.map);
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
  MapWorker blocked(*b.context, b.config.map);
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
