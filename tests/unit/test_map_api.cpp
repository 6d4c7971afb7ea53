// The map's API requests, in process: a real ApiServer on loopback with its loop on a thread, a
// real map worker fed a synthetic survey, real TCP clients. map_info, slice, changes (paged,
// mirrored, resynchronised), snapshot, the map stream, every error path, a client that never
// reads, and the cavemap CLI (slice and export) against the live server and against map files.

#include <png.h>
#include <sys/wait.h>

#include <csetjmp>
#include <cstdio>
#include <fstream>
#include <future>
#include <thread>

#include <gtest/gtest.h>

#include <octomap/AbstractOcTree.h>
#include <octomap/OcTree.h>
#include <algorithm>
#include <boost/asio/executor_work_guard.hpp>
#include <boost/asio/post.hpp>

#include "api_test_client.hpp"
#include "cavemap/daemon/api_server.hpp"
#include "cavemap/daemon/config.hpp"
#include "cavemap/daemon/map_api.hpp"
#include "cavemap/daemon/map_worker.hpp"
#include "cavemap/daemon/watch_hub.hpp"
#include "cavemap/drivers/bus.hpp"
#include "cavemap/drivers/raw_sink.hpp"
#include "cavemap/mapping/map_export.hpp"
#include "cavemap/mapping/map_file.hpp"
#include "cavemap/mapping/map_params_json.hpp"
#include "cavemap/protocol/api/base64.hpp"
#include "daemon_core.hpp"
#include "map_workload.hpp"
#include "test_support.hpp"

using namespace cavemap;
using namespace std::chrono_literals;
using nlohmann::json;

namespace {

std::vector<test::Sweep> survey() {
  test::SurveyOptions o;
  o.stations = 2;
  o.pings_per_sweep = 60;
  return test::make_survey(o);
}

struct MapApiTest : testing::Test, test::DaemonCore {
  test::TempDir dir;
  std::unique_ptr<daemon::MapWorker> worker;
  std::unique_ptr<daemon::MapApi> map_api;
  std::vector<test::Sweep> sweeps = survey();

  // with_worker false: the map is disabled. start_worker false: enabled but not yet published.
  void start(bool with_worker = true, bool start_worker = true, std::size_t queue_bytes = 8 << 20) {
    config.state_dir = dir.path() / "state";
    config.api.port = 0;
    config.api.max_queue_bytes = queue_bytes;
    config.map.publish_interval = 20ms;
    config.map.save_interval = 3600s;
    // The slice model marks walls from the first ping (the fan model learns the background for
    // 64 pings first); what is measured here is the API, whatever made the cells.
    config.map.beam.shape = mapping::BeamShape::slice;
    make_context();
    if (with_worker) worker = std::make_unique<daemon::MapWorker>(*context, config.map);
    map_api = std::make_unique<daemon::MapApi>(*context, worker.get());
    map_api->start();
    if (worker && start_worker) worker->start();
    run_loop();
  }
  void TearDown() override {
    if (!loop.joinable()) return;
    on_loop([this] {
      api->stop();
      map_api->stop();
      return 0;
    });
    if (worker) worker->stop();
    stop_loop();
  }
  test::ApiTestClient client() {
    auto c = test::ApiTestClient::connect(port(), 5s);
    EXPECT_TRUE(c);
    EXPECT_TRUE(c->read_json());  // greeting
    return std::move(*c);
  }
  // Feeds sweeps [from, to) and waits until they are integrated and published.
  void feed(std::size_t from, std::size_t to) {
    std::uint64_t n = worker->stats().rays_integrated;
    for (std::size_t i = from; i < to; ++i) {
      for (const auto& r : sweeps[i].rays) ASSERT_TRUE(worker->submit(r));
      n += sweeps[i].rays.size();
    }
    const auto deadline = std::chrono::steady_clock::now() + 20s;
    while (std::chrono::steady_clock::now() < deadline) {
      // Integrated and in the snapshot readers get (the worker publishes within
      // publish_interval of integrating).
      if (worker->stats().rays_published >= n) return;
      std::this_thread::sleep_for(5ms);  // polling a worker thread; nothing here is timing
    }
    FAIL() << "rays not integrated and published in time";
  }
  // The connection is still usable after an ERROR.
  static void still_open(test::ApiTestClient& c) {
    auto v = c.request({{"cmd", "no_such_command"}}, "ERROR");
    ASSERT_TRUE(v) << "the connection was closed";
  }
};

std::string error_of(test::ApiTestClient& c, const json& req) {
  auto r = c.request(req, "ERROR");
  EXPECT_TRUE(r) << req.dump();
  return r ? (*r)["message"].get<std::string>() : std::string();
}

// Applies CHANGES pages to a mirror until complete; returns the version the mirror is at.
std::uint64_t sync(test::ApiTestClient& c, std::optional<mapping::OctreeMap>& mirror,
                   std::uint64_t since, std::string& lineage, int page_bricks,
                   int* pages = nullptr) {
  json after = nullptr;
  std::uint64_t version = 0;
  bool first = true;
  while (true) {
    json req = {{"cmd", "changes"}, {"since", since}, {"max_bricks", page_bricks}};
    if (!lineage.empty()) req["lineage"] = lineage;
    if (!after.is_null()) req["after"] = after;
    auto page = c.request(req, "CHANGES");
    EXPECT_TRUE(page);
    if (!page) return 0;
    if (pages != nullptr) ++*pages;
    if (first) {
      version = (*page)["version"];
      if ((*page)["resync"].get<bool>() || !mirror) mirror.emplace();
      lineage = (*page)["lineage"];
      first = false;
    }
    EXPECT_LE((*page)["bricks"].size(), static_cast<std::size_t>(page_bricks));
    for (const auto& b : (*page)["bricks"]) {
      const auto cells = protocol::api::base64_decode(b["cells"].get<std::string>());
      EXPECT_TRUE(cells && cells->size() == 512);
      const mapping::BrickKey key{b["key"][0], b["key"][1], b["key"][2]};
      std::copy(cells->begin(), cells->end(), mirror->brick_for_write(key));
    }
    if ((*page)["complete"].get<bool>()) break;
    after = (*page)["next"];
  }
  return version;
}

void expect_same_cells(const mapping::MapSnapshot& a, const mapping::MapSnapshot& b) {
  std::uint64_t n = 0;
  a.for_each_brick([&](const mapping::BrickView<3>& v) {
    for (int i = 0; i < 512; ++i) {
      ASSERT_EQ(b.get(mapping::MapSnapshot::Geometry::cell_at(v.key, i)), v.cells[i]);
      n += v.cells[i] != mapping::kUnknownCell;
    }
  });
  EXPECT_EQ(n, b.stats(true).known_cells);
}

}  // namespace

TEST_F(MapApiTest, MapInfoDescribesTheLatestSnapshot) {
  start();
  feed(0, 2);
  auto c = client();
  auto info = c.request({{"cmd", "map_info"}}, "MAP_INFO");
  ASSERT_TRUE(info);
  const auto snap = worker->snapshot();
  const auto st = snap->stats(true);
  EXPECT_EQ((*info)["version"], snap->version());
  EXPECT_EQ((*info)["lineage"], mapping::lineage_string(snap->lineage()));
  EXPECT_EQ((*info)["bricks"], st.bricks);
  EXPECT_EQ((*info)["known_cells"], st.known_cells);
  EXPECT_EQ((*info)["memory_bytes"], st.bytes);
  EXPECT_DOUBLE_EQ((*info)["resolution_m"].get<double>(), 0.1);
  EXPECT_EQ((*info)["params"]["brick_side"], 8);
  const auto box = mapping::known_cell_box(*snap);
  ASSERT_TRUE(box);
  EXPECT_NEAR((*info)["bounds"]["min"][2].get<double>(), box->lo.z * 0.1, 1e-9);
  EXPECT_NEAR((*info)["bounds"]["max"][0].get<double>(), (box->hi.x + 1) * 0.1, 1e-9);
}

TEST_F(MapApiTest, SliceIsTheSnapshotsSliceCellForCell) {
  start();
  feed(0, 2);
  auto c = client();
  const auto snap = worker->snapshot();
  const auto box = mapping::known_cell_box(*snap);
  ASSERT_TRUE(box);
  const double mid_z = (box->lo.z + box->hi.z) / 2 * 0.1 + 0.05;
  const double mid_y = (box->lo.y + box->hi.y) / 2 * 0.1 + 0.05;
  for (const json& req :
       {json{{"cmd", "slice"}, {"axis", "x"}, {"position", 0.05}},
        json{{"cmd", "slice"}, {"axis", "z"}, {"z", mid_z}, {"factor", 3}, {"reduce", "mean"}},
        json{{"cmd", "slice"}, {"axis", "y"}, {"position", mid_y}, {"bounds", {-3, -3, 3, 3}}}}) {
    auto r = c.request(req, "SLICE");
    ASSERT_TRUE(r) << req.dump();
    mapping::SliceRequest want;
    want.axis = *mapping::parse_slice_axis(req["axis"].get<std::string>());
    want.position_m = req.contains("position") ? req["position"].get<double>() : mid_z;
    want.factor = req.value("factor", 1);
    want.reduce = *mapping::parse_slice_reduce(req.value("reduce", std::string("max")));
    if (req.contains("bounds")) want.bounds = std::array<double, 4>{-3, -3, 3, 3};
    auto s = mapping::extract_slice(*snap, want);
    ASSERT_TRUE(s) << s.error();
    EXPECT_EQ((*r)["version"], snap->version());
    EXPECT_EQ((*r)["width"], s->width);
    EXPECT_EQ((*r)["height"], s->height);
    EXPECT_DOUBLE_EQ((*r)["origin"][0].get<double>(), s->origin_u);
    EXPECT_DOUBLE_EQ((*r)["origin"][1].get<double>(), s->origin_v);
    EXPECT_EQ(protocol::api::base64_decode((*r)["cells"].get<std::string>()), s->cells);
    std::size_t walls = 0;
    for (auto v : s->cells) walls += v > 140;
    EXPECT_GT(walls, 0U) << "the slice crosses the tunnel wall: " << req.dump();
  }
}

TEST_F(MapApiTest, ChangesMirrorTheMapPageByPageAndThenOnlyWhatChanged) {
  start();
  feed(0, 1);
  auto c = client();
  std::optional<mapping::OctreeMap> mirror;
  std::string lineage;
  int pages = 0;
  const std::uint64_t v1 = sync(c, mirror, 0, lineage, 50, &pages);
  const auto snap1 = worker->snapshot();
  ASSERT_EQ(v1, snap1->version());
  EXPECT_GT(pages, 2) << "small pages: the cursor was used";
  expect_same_cells(*snap1, mirror->snapshot());

  feed(1, 2);
  const auto snap2 = worker->snapshot();
  std::uint64_t changed = 0;
  snap2->for_each_brick_changed_since(v1, [&](const auto&) { ++changed; });
  ASSERT_GT(changed, 0U);
  auto page = c.request(
      {{"cmd", "changes"}, {"since", v1}, {"lineage", lineage}, {"max_bricks", 4096}}, "CHANGES");
  ASSERT_TRUE(page);
  EXPECT_EQ((*page)["bricks"].size(), changed) << "only the bricks written after v1";
  EXPECT_FALSE((*page)["resync"].get<bool>());
  sync(c, mirror, v1, lineage, 4096);
  expect_same_cells(*snap2, mirror->snapshot());

  // Another lineage (the daemon restarted from a file, say): start again from nothing.
  std::string other = "0123456789abcdef";
  auto re = c.request({{"cmd", "changes"}, {"since", v1}, {"lineage", other}, {"max_bricks", 1}},
                      "CHANGES");
  ASSERT_TRUE(re);
  EXPECT_TRUE((*re)["resync"].get<bool>());
  EXPECT_EQ((*re)["since"], 0);
  // A version from the future on the right lineage is a resync too.
  re = c.request({{"cmd", "changes"}, {"since", 1u << 30}, {"lineage", lineage}, {"max_bricks", 1}},
                 "CHANGES");
  ASSERT_TRUE(re);
  EXPECT_TRUE((*re)["resync"].get<bool>());
}

TEST_F(MapApiTest, SnapshotWritesAMapFileTheDaemonNames) {
  start();
  feed(0, 1);
  auto c = client();
  auto r = c.request({{"cmd", "snapshot"}}, "SNAPSHOT");
  ASSERT_TRUE(r);
  const std::string file = (*r)["file"];
  EXPECT_EQ(file.rfind("snapshots/map-", 0), 0U) << file;
  auto loaded = mapping::load_map<3>(config.state_dir / file);
  ASSERT_TRUE(loaded) << loaded.error();
  EXPECT_EQ(loaded->version(), (*r)["version"].get<std::uint64_t>() + 1);
  expect_same_cells(*worker->snapshot(), loaded->snapshot());
  for (const char* key : {"file", "path", "name"}) {
    EXPECT_NE(error_of(c, {{"cmd", "snapshot"}, {key, "/etc/passwd"}}).find("not accepted"),
              std::string::npos);
  }
  still_open(c);
}

TEST_F(MapApiTest, TheMapStreamReportsNewSnapshots) {
  start();
  auto c = client();
  ASSERT_TRUE(c.request({{"cmd", "watch"}, {"streams", {{"map", 10}}}}, "WATCH"));
  feed(0, 1);
  std::optional<json> event;
  for (int i = 0; i < 50 && !event; ++i) {
    auto j = c.read_json(2s);
    ASSERT_TRUE(j);
    if ((*j)["class"] == "MAP" && (*j)["bricks_changed"].get<int>() > 0) event = j;
  }
  ASSERT_TRUE(event);
  EXPECT_EQ((*event)["lineage"], mapping::lineage_string(worker->snapshot()->lineage()));
  EXPECT_LE((*event)["version"].get<std::uint64_t>(), worker->snapshot()->version());
}

TEST_F(MapApiTest, BadArgumentsAreErrorsAndTheConnectionStaysOpen) {
  start();
  feed(0, 1);
  auto c = client();
  const std::vector<std::pair<json, std::string>> cases = {
      {{{"cmd", "slice"}, {"position", 0}}, "\"axis\" is required"},
      {{{"cmd", "slice"}, {"axis", "w"}, {"position", 0}}, "axis \"w\" is not"},
      {{{"cmd", "slice"}, {"axis", 3}, {"position", 0}}, "\"axis\" must be a string"},
      {{{"cmd", "slice"}, {"axis", "z"}}, "\"position\" (metres along z) is required"},
      {{{"cmd", "slice"}, {"axis", "z"}, {"position", 0}, {"z", 0}}, "give the position once"},
      {{{"cmd", "slice"}, {"axis", "z"}, {"position", "deep"}}, "must be a number"},
      {{{"cmd", "slice"}, {"axis", "z"}, {"position", 500}}, "is outside the map (z from"},
      {{{"cmd", "slice"}, {"axis", "z"}, {"position", 0}, {"bounds", {1, 2, 3}}}, "four numbers"},
      {{{"cmd", "slice"}, {"axis", "z"}, {"position", 0}, {"bounds", {3, 0, 1, 1}}}, "not a box"},
      {{{"cmd", "slice"}, {"axis", "z"}, {"position", 0}, {"bounds", {500, 500, 600, 600}}},
       "the bounds hold no known cell: the map spans x"},
      {{{"cmd", "slice"}, {"axis", "z"}, {"position", 0}, {"factor", 0}},
       "\"factor\": 0 is out of range"},
      {{{"cmd", "slice"}, {"axis", "z"}, {"position", 0}, {"factor", 1.5}}, "must be an integer"},
      {{{"cmd", "slice"}, {"axis", "z"}, {"position", 0}, {"reduce", "median"}},
       "reduce \"median\""},
      {{{"cmd", "changes"}, {"since", -1}}, "\"since\" must be a map version"},
      {{{"cmd", "changes"}, {"since", 5}}, "needs the \"lineage\""},
      {{{"cmd", "changes"}, {"lineage", "xyz"}}, "\"lineage\" must be the 16 hex digits"},
      {{{"cmd", "changes"}, {"lineage", 12}}, "\"lineage\" must be the 16 hex digits"},
      {{{"cmd", "changes"}, {"after", {1, 2}}}, "\"after\" must be the [x, y, z]"},
      {{{"cmd", "changes"}, {"after", {1, 2, 1e10}}}, "\"after\" must be the [x, y, z]"},
      {{{"cmd", "changes"}, {"max_bricks", 5000}}, "\"max_bricks\": 5000 is out of range"},
  };
  for (const auto& [req, want] : cases) {
    const std::string m = error_of(c, req);
    EXPECT_NE(m.find(want), std::string::npos) << req.dump() << " -> " << m;
  }
  still_open(c);
}

// Bounds far beyond the map cost only the map: they are clipped to its extent, on their own
// pixel grid, so this request (4·10^12 cells as asked) is answered at once, and the map's other
// requests are not held up.
TEST_F(MapApiTest, AHugeSliceIsClippedToTheMapAndAnsweredAtOnce) {
  start();
  feed(0, 1);
  auto c = client();
  const auto snap = worker->snapshot();
  const auto box = mapping::known_cell_box(*snap);
  ASSERT_TRUE(box);
  const auto t0 = std::chrono::steady_clock::now();
  auto s = c.request({{"cmd", "slice"},
                      {"axis", "z"},
                      {"position", (box->lo.z + box->hi.z) / 2 * 0.1 + 0.05},
                      {"bounds", {-5000, -5000, 5000, 5000}},
                      {"factor", 1024}},
                     "SLICE");
  const double took = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  ASSERT_TRUE(s);
  EXPECT_LT(took, 2.0);
  // Pixels of 1024 cells (102.4 m) on the grid the bounds start: those that hold the map.
  const auto first = [](std::int32_t lo) { return (lo + 50000) / 1024; };
  const auto end = [](std::int32_t hi) { return (hi + 1 + 50000 + 1023) / 1024; };
  EXPECT_EQ((*s)["width"], end(box->hi.x) - first(box->lo.x));
  EXPECT_EQ((*s)["height"], end(box->hi.y) - first(box->lo.y));
  EXPECT_NEAR((*s)["origin"][0].get<double>(), -5000 + first(box->lo.x) * 102.4, 1e-6);
  EXPECT_NEAR((*s)["origin"][1].get<double>(), -5000 + first(box->lo.y) * 102.4, 1e-6);
  // Factor 1: the clipped slice is exactly the known extent, and equals the slice without bounds.
  auto clipped = c.request({{"cmd", "slice"},
                            {"axis", "z"},
                            {"position", box->lo.z * 0.1 + 0.05},
                            {"bounds", {-5000, -5000, 5000, 5000}}},
                           "SLICE");
  auto plain =
      c.request({{"cmd", "slice"}, {"axis", "z"}, {"position", box->lo.z * 0.1 + 0.05}}, "SLICE");
  ASSERT_TRUE(clipped && plain);
  for (const char* k : {"width", "height", "origin", "cells"}) {
    EXPECT_EQ((*clipped)[k], (*plain)[k]) << k;
  }
  EXPECT_EQ((*clipped)["width"], box->hi.x - box->lo.x + 1);
  EXPECT_TRUE(c.request({{"cmd", "map_info"}}, "MAP_INFO"));
}

TEST_F(MapApiTest, NoMapYetAndNoMapAtAllAreErrors) {
  start(/*with_worker=*/true, /*start_worker=*/false);
  auto c = client();
  for (const char* cmd : {"map_info", "changes", "snapshot"}) {
    EXPECT_NE(error_of(c, {{"cmd", cmd}}).find("no map yet"), std::string::npos) << cmd;
  }
  EXPECT_NE(error_of(c, {{"cmd", "slice"}, {"axis", "z"}, {"position", 0}}).find("no map yet"),
            std::string::npos);
  still_open(c);
}

TEST_F(MapApiTest, ADisabledMapIsAnError) {
  start(/*with_worker=*/false);
  auto c = client();
  EXPECT_NE(error_of(c, {{"cmd", "map_info"}}).find("disabled in the configuration"),
            std::string::npos);
  still_open(c);
}

TEST_F(MapApiTest, AnEmptyMapCannotBeSliced) {
  start();
  // The worker publishes its empty map at start.
  while (!worker->snapshot()) std::this_thread::sleep_for(5ms);
  auto c = client();
  EXPECT_NE(error_of(c, {{"cmd", "slice"}, {"axis", "z"}, {"position", 0}}).find("no known cells"),
            std::string::npos);
  auto info = c.request({{"cmd", "map_info"}}, "MAP_INFO");
  ASSERT_TRUE(info);
  EXPECT_TRUE((*info)["bounds"].is_null());
}

TEST_F(MapApiTest, AClientThatNeverReadsIsDroppedWhileTheMapAndOthersCarryOn) {
  start(true, true, 256 * 1024);
  feed(0, 1);
  auto sleeper = client();
  auto reader = client();
  // Slices of 36 m × 36 m, clipped to the map's 330 × 292 cells there (128 kB of base64, under
  // the 192 kB a reply may take with this queue bound); the sleeper never reads its replies.
  const json big = {
      {"cmd", "slice"}, {"axis", "x"}, {"position", 0.05}, {"bounds", {-18, -18, 18, 18}}};
  const std::uint64_t dropped0 = on_loop([this] { return api->dropped_clients(); });
  const auto waiting = [this] {
    return map_api->status()->at("queries_waiting").get<std::size_t>();  // thread-safe
  };
  bool dropped = false;
  int sent = 0;
  std::size_t max_waiting = 0;
  const auto t0 = std::chrono::steady_clock::now();
  while (!dropped && std::chrono::steady_clock::now() - t0 < 30s) {
    // Keep the sleeper's share of the query queue full (its cap is 4), so that big replies keep
    // piling up for it: past the kernel's socket buffers, into its bounded queue.
    if (waiting() < daemon::kMaxQueuedQueriesPerClient) {
      if (!sleeper.send_line(big.dump())) break;
      ++sent;
      // Meanwhile the map keeps integrating and another client keeps being served.
      if (sent % 20 == 0) {
        ASSERT_TRUE(reader.request({{"cmd", "map_info"}}, "MAP_INFO"));
      }
      // One more than the cap, now and then: refused at once with "busy", not queued.
      // A send fails once the server has dropped the sleeper, which may be mid-burst: that ends
      // the loop as the first send's failure does.
      bool closed = false;
      if (sent % 5 == 1) {
        for (std::size_t i = 0; i <= daemon::kMaxQueuedQueriesPerClient && !closed; ++i) {
          closed = !sleeper.send_line(big.dump());
        }
      }
      if (closed) break;
    } else {
      std::this_thread::sleep_for(1ms);  // polling the query thread's progress
    }
    // Only the sleeper's queries wait (the reader's are answered before it asks again): a
    // refused burst must not cost the per-client count a place it never took.
    max_waiting = std::max(max_waiting, waiting());
    dropped = on_loop([this] { return api->dropped_clients(); }) > dropped0;
  }
  EXPECT_LE(max_waiting, daemon::kMaxQueuedQueriesPerClient)
      << "more of the sleeper's queries waited than its cap";
  // A send that failed ended the loop: the server closed the sleeper after counting the drop.
  dropped = on_loop([this] { return api->dropped_clients(); }) > dropped0;
  EXPECT_TRUE(dropped) << "the sleeper's queue is bounded: it must be dropped";
  EXPECT_GT(on_loop([this] { return map_api->status()->at("refused_busy").get<std::uint64_t>(); }),
            0U)
      << "the sleeper's burst was capped per client";
  feed(1, 2);  // the writer was never held up
  EXPECT_EQ(worker->stats().rays_dropped, 0U);
  auto r = reader.request(big, "SLICE");
  ASSERT_TRUE(r);
  EXPECT_EQ((*r)["version"], worker->snapshot()->version());
}

// --- the CLI ---------------------------------------------------------------------------------

namespace {

struct CliRun {
  int status;
  std::string out;
};
CliRun cavemap_cli(const std::string& args) {
  const std::string cmd = (test::bin_dir() / "cavemap").string() + " " + args + " 2>&1";
  FILE* p = popen(cmd.c_str(), "r");
  std::string out;
  char buf[4096];
  while (std::size_t n = std::fread(buf, 1, sizeof buf, p)) out.append(buf, n);
  const int st = pclose(p);
  return {WIFEXITED(st) ? WEXITSTATUS(st) : -1, out};
}

struct Png {
  int width = 0, height = 0;
  std::vector<std::uint8_t> rgb;
  std::map<std::string, std::string> text;
  [[nodiscard]] mapping::Rgb at(int x, int y) const {
    const std::size_t i = (static_cast<std::size_t>(y) * static_cast<std::size_t>(width) +
                           static_cast<std::size_t>(x)) *
                          3;
    return {rgb[i], rgb[i + 1], rgb[i + 2]};
  }
};

// The PNG's text chunks, which libpng's simplified API does not read: its full reader, which
// reports an error by longjmp back here. Nothing in this frame changes after the setjmp and no
// C++ object lives across it, so a longjmp clobbers nothing and skips no destructor.
bool read_png_text(png_structp png, png_infop info, std::FILE* f,
                   std::map<std::string, std::string>* out) {
  if (setjmp(png_jmpbuf(png)) != 0) return false;
  png_init_io(png, f);
  png_read_png(png, info, PNG_TRANSFORM_IDENTITY, nullptr);
  png_textp text = nullptr;
  const int n = png_get_text(png, info, &text, nullptr);
  for (int i = 0; i < n; ++i) (*out)[text[i].key] = text[i].text;
  return true;
}

std::optional<Png> read_png(const std::filesystem::path& path) {
  png_image img{};
  img.version = PNG_IMAGE_VERSION;
  if (!png_image_begin_read_from_file(&img, path.c_str())) return std::nullopt;
  img.format = PNG_FORMAT_RGB;
  Png out;
  out.width = static_cast<int>(img.width);
  out.height = static_cast<int>(img.height);
  out.rgb.resize(PNG_IMAGE_SIZE(img));
  if (!png_image_finish_read(&img, nullptr, out.rgb.data(), 0, nullptr)) return std::nullopt;
  std::FILE* f = std::fopen(path.c_str(), "rb");
  if (f == nullptr) return std::nullopt;
  png_structp png = png_create_read_struct(PNG_LIBPNG_VER_STRING, nullptr, nullptr, nullptr);
  png_infop info = png != nullptr ? png_create_info_struct(png) : nullptr;
  const bool read = info != nullptr && read_png_text(png, info, f, &out.text);
  png_destroy_read_struct(&png, &info, nullptr);
  std::fclose(f);
  if (!read) return std::nullopt;
  return out;
}

}  // namespace

TEST_F(MapApiTest, CliSlicesAndExportsTheLiveMapAndMapFiles) {
  start();
  feed(0, 2);
  const auto snap = worker->snapshot();
  const auto d = dir.path();
  const std::string live = fmt::format("--port {}", port());

  // A PNG slice from the live daemon: decoded back, the plot's pixels are the slice's colours.
  CliRun r = cavemap_cli("slice " + live + " --axis x --at 0.05 -o " + (d / "x.png").string());
  ASSERT_EQ(r.status, 0) << r.out;
  auto png = read_png(d / "x.png");
  ASSERT_TRUE(png);
  mapping::SliceRequest req;
  req.axis = mapping::SliceAxis::x;
  req.position_m = 0.05;
  const auto slice = mapping::extract_slice(*snap, req);
  ASSERT_TRUE(slice);
  // The layout of tools/src/slice_output.cpp: the plot's left edge at x = 64, cells zoomed to
  // make the longest side at least 512 pixels (at most 16×), its top 32 pixels down, 18 more for
  // each further line of the title (found here by the frame's top line, all ink, just above).
  const int zoom = std::clamp(512 / std::max(slice->width, slice->height), 1, 16);
  const int plot_px = slice->width * zoom;
  int top = -1;
  for (int y = 0; y < png->height && top < 0; ++y) {
    bool frame = true;
    for (int x = 63; x <= 64 + plot_px && frame; ++x) {
      const mapping::Rgb c = png->at(x, y);
      frame = c.r == 0 && c.g == 0 && c.b == 0;
    }
    if (frame) top = y + 1;
  }
  ASSERT_TRUE(top == 32 || top == 32 + 18 || top == 32 + 36) << top;
  EXPECT_EQ(png->width, 64 + plot_px + 24);
  EXPECT_EQ(png->height, top + slice->height * zoom + 72);
  const mapping::LogOddsScale scale = snap->scale();
  for (int row = 0; row < slice->height; row += 3) {
    for (int col = 0; col < slice->width; col += 3) {
      const std::uint8_t v = slice->at(col, row);
      const mapping::Rgb want = v == mapping::kUnknownCell
                                    ? mapping::Rgb{128, 128, 128}
                                    : mapping::probability_colour(scale.probability(v));
      const mapping::Rgb got =
          png->at(64 + col * zoom + zoom / 2, top + (slice->height - 1 - row) * zoom + zoom / 2);
      ASSERT_TRUE(got.r == want.r && got.g == want.g && got.b == want.b) << col << "," << row;
    }
  }

  // A narrow slice (a tunnel's cross-section): its title, which ends with the map version, is
  // broken after its commas into lines that fit, and the plot moves down under them; nothing is
  // cut off at the right edge.
  r = cavemap_cli("slice " + live + " --axis x --at 0.05 --bounds 0,0,0.5,5 -o " +
                  (d / "narrow.png").string());
  ASSERT_EQ(r.status, 0) << r.out;
  auto narrow = read_png(d / "narrow.png");
  ASSERT_TRUE(narrow);
  const std::string& narrow_title = narrow->text["Title"];
  ASSERT_NE(narrow_title.find(", map version "), std::string::npos) << narrow_title;
  const auto inked_rows = [&](int from_y, int to_y, int from_x, int to_x) {
    int rows = 0;
    for (int y = from_y; y < to_y; ++y) {
      bool ink = false;
      for (int x = from_x; x < to_x; ++x) {
        const mapping::Rgb c = narrow->at(x, y);
        ink = ink || (c.r == 0 && c.g == 0 && c.b == 0);
      }
      rows += ink ? 1 : 0;
    }
    return rows;
  };
  // Three lines of 2× text (14 pixels each, 18 apart) from y = 6, the plot's frame below them.
  EXPECT_EQ(inked_rows(6, 6 + 14, 64, narrow->width), 14);
  EXPECT_GT(inked_rows(6 + 18, 6 + 18 + 14, 64, narrow->width), 10);
  EXPECT_GT(inked_rows(6 + 36, 6 + 36 + 14, 64, narrow->width), 10);
  EXPECT_EQ(inked_rows(0, 6 + 54, narrow->width - 24, narrow->width), 0)
      << "ink in the right margin: the title runs off the image";
  // Not widened for the whole title on one line: at most its widest piece, "map version N".
  const int widest_piece_px =
      (static_cast<int>(narrow_title.size() - narrow_title.find("map version")) * 6 - 1) * 2;
  EXPECT_LE(narrow->width, 64 + std::max(widest_piece_px, 14 * 6 * 2) + 24);

  // Terminal art from the live daemon.
  r = cavemap_cli("slice " + live + " --axis x --at 0.05 --columns 60");
  ASSERT_EQ(r.status, 0) << r.out;
  EXPECT_NE(r.out.find('#'), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("y right, z up"), std::string::npos) << r.out;

  // An OctoMap export of the live map, loaded by OctoMap and compared cell by cell.
  r = cavemap_cli("export " + live + " -o " + (d / "live.bt").string());
  ASSERT_EQ(r.status, 0) << r.out;
  {
    octomap::OcTree tree(0.1);
    ASSERT_TRUE(tree.readBinary((d / "live.bt").string()));
    std::uint64_t n = 0;
    snap->for_each_brick([&](const mapping::BrickView<3>& b) {
      for (int i = 0; i < 512; ++i) {
        const auto k = mapping::MapSnapshot::Geometry::cell_at(b.key, i);
        const auto* node = tree.search(octomap::OcTreeKey(static_cast<std::uint16_t>(k.x + 32768),
                                                          static_cast<std::uint16_t>(k.y + 32768),
                                                          static_cast<std::uint16_t>(k.z + 32768)));
        if (b.cells[i] == mapping::kUnknownCell) {
          ASSERT_EQ(node, nullptr);
          continue;
        }
        ASSERT_NE(node, nullptr);
        ASSERT_EQ(tree.isNodeOccupied(node), b.cells[i] > mapping::kUnknownCell);
        ++n;
      }
    });
    EXPECT_EQ(n, snap->stats(true).known_cells);
  }

  // From a map file.
  const auto file = d / "survey.cvm";
  ASSERT_TRUE(mapping::save_map(*snap, file));
  const std::string from_file = "--map " + file.string();
  r = cavemap_cli("slice " + from_file + " --axis x --at 0.05 -o " + (d / "x.csv").string());
  ASSERT_EQ(r.status, 0) << r.out;
  {
    std::ifstream csv(d / "x.csv");
    std::string line;
    std::getline(csv, line);
    EXPECT_EQ(line, "x,y,z,value,probability");
    std::size_t rows = 0, mismatches = 0;
    while (std::getline(csv, line)) {
      double x, y, z, p;
      int v;
      ASSERT_EQ(std::sscanf(line.c_str(), "%lf,%lf,%lf,%d,%lf", &x, &y, &z, &v, &p), 5) << line;
      const int col = static_cast<int>(rows % static_cast<std::size_t>(slice->width));
      const int row = static_cast<int>(rows / static_cast<std::size_t>(slice->width));
      mismatches += v != slice->at(col, row);
      EXPECT_NEAR(y, slice->origin_u + (col + 0.5) * slice->pixel_m, 1e-3);
      EXPECT_NEAR(z, slice->origin_v + (row + 0.5) * slice->pixel_m, 1e-3);
      EXPECT_NEAR(x, 0.05, 1e-9);
      ++rows;
    }
    EXPECT_EQ(rows, slice->cells.size());
    EXPECT_EQ(mismatches, 0U);
  }
  std::uint64_t occupied = 0;
  snap->for_each_brick([&](const mapping::BrickView<3>& b) {
    for (int i = 0; i < 512; ++i) occupied += snap->scale().probability(b.cells[i]) > 0.5;
  });
  r = cavemap_cli("export " + from_file + " -o " + (d / "m.ply").string());
  ASSERT_EQ(r.status, 0) << r.out;
  EXPECT_NE(test::read_file(d / "m.ply").find(fmt::format("element vertex {}\n", occupied)),
            std::string::npos);
  r = cavemap_cli("export " + from_file + " -o " + (d / "m.xyz").string());
  ASSERT_EQ(r.status, 0) << r.out;
  {
    const std::string xyz = test::read_file(d / "m.xyz");
    EXPECT_EQ(static_cast<std::uint64_t>(std::count(xyz.begin(), xyz.end(), '\n')), occupied);
  }
  r = cavemap_cli("export " + from_file + " -o " + (d / "m.ot").string());
  ASSERT_EQ(r.status, 0) << r.out;
  {
    std::unique_ptr<octomap::AbstractOcTree> t(
        octomap::AbstractOcTree::read((d / "m.ot").string()));
    ASSERT_NE(t, nullptr);
    auto* tree = dynamic_cast<octomap::OcTree*>(t.get());
    ASSERT_NE(tree, nullptr);
    EXPECT_EQ(tree->getNumLeafNodes(), snap->stats(true).known_cells);
  }
  r = cavemap_cli("export " + from_file + " --format png-stack --axis z --step 5 -o " +
                  (d / "stack").string());
  ASSERT_EQ(r.status, 0) << r.out;
  {
    const auto box = mapping::known_cell_box(*snap);
    std::size_t n = 0;
    for (const auto& e : std::filesystem::directory_iterator(d / "stack")) {
      auto img = read_png(e.path());
      ASSERT_TRUE(img) << e.path();
      ++n;
    }
    EXPECT_EQ(n, static_cast<std::size_t>((box->hi.z - box->lo.z) / 5 + 1));
  }

  // Bad input: one-line reasons, exit 1.
  { std::ofstream(d / "bad.cvm") << "not a map file at all"; }
  r = cavemap_cli("export --map " + (d / "bad.cvm").string() + " -o " + (d / "bad.ply").string());
  EXPECT_EQ(r.status, 1) << r.out;
  EXPECT_NE(r.out.find("bad.cvm"), std::string::npos) << r.out;
  EXPECT_FALSE(std::filesystem::exists(d / "bad.ply"));
  r = cavemap_cli("slice " + from_file + " --axis w");
  EXPECT_EQ(r.status, 1) << r.out;
  EXPECT_NE(r.out.find("axis \"w\""), std::string::npos) << r.out;
  r = cavemap_cli("slice " + from_file + " --axis z --at 900");
  EXPECT_EQ(r.status, 1) << r.out;
  EXPECT_NE(r.out.find("outside the map"), std::string::npos) << r.out;
  r = cavemap_cli("slice " + live + " --axis z --at 900");
  EXPECT_EQ(r.status, 1) << r.out;
  EXPECT_NE(r.out.find("outside the map"), std::string::npos) << r.out;
  r = cavemap_cli("export " + from_file + " -o " + (d / "m.obj").string());
  EXPECT_EQ(r.status, 1) << r.out;
  EXPECT_NE(r.out.find("cannot tell the format"), std::string::npos) << r.out;
  const test::RefusingPort nobody;
  r = cavemap_cli(fmt::format("export --port {} -o {}", nobody.port(), (d / "x.ply").string()));
  EXPECT_EQ(r.status, 1) << r.out;
}
