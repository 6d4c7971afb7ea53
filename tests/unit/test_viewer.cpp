// The live viewer's parts without a network: the page's binary frames, Foxglove's messages and
// schemas, the file table, the token check, the live model, and the api.http configuration.

#include <atomic>
#include <bit>
#include <chrono>
#include <cmath>
#include <cstring>
#include <fstream>
#include <future>
#include <map>
#include <set>
#include <thread>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "cavemap/daemon/config.hpp"
#include "cavemap/mapping/work_thread.hpp"
#include "cavemap/protocol/api/base64.hpp"
#include "cavemap/viewer/foxglove_messages.hpp"
#include "cavemap/viewer/live_model.hpp"
#include "cavemap/viewer/page_frames.hpp"
#include "cavemap/viewer/viewer_server.hpp"
#include "cavemap/viewer/web_files.hpp"
#include "test_support.hpp"

using namespace cavemap;
using mapping::BrickKey;
using mapping::CellKey;

namespace {

// A page frame read back the way viewer.js reads it.
struct DecodedFrame {
  int kind = 0, flags = 0, layer = 0;
  double version = 0;
  std::map<std::tuple<int, int, int>, std::map<int, int>> bricks;  // key -> index -> value
  std::vector<int> encodings;
};

template <class T>
T get(const std::string& s, std::size_t& o) {
  T v;
  EXPECT_LE(o + sizeof(T), s.size());
  std::memcpy(&v, s.data() + o, sizeof(T));
  o += sizeof(T);
  return v;
}

DecodedFrame decode(const std::string& s) {
  DecodedFrame f;
  std::size_t o = 0;
  f.kind = get<std::uint8_t>(s, o);
  f.flags = get<std::uint8_t>(s, o);
  f.layer = get<std::uint8_t>(s, o);
  o += 1;
  const auto count = get<std::uint32_t>(s, o);
  f.version = get<double>(s, o);
  for (std::uint32_t b = 0; b < count; ++b) {
    const auto x = get<std::int32_t>(s, o), y = get<std::int32_t>(s, o),
               z = get<std::int32_t>(s, o);
    const auto n = get<std::uint16_t>(s, o);
    const auto enc = get<std::uint8_t>(s, o);
    o += 1;
    f.encodings.push_back(enc);
    std::vector<int> idx;
    if (enc == 0) {
      for (int i = 0; i < n; ++i) idx.push_back(get<std::uint16_t>(s, o));
    } else {
      for (int byte = 0; byte < 64; ++byte) {
        const auto bits = get<std::uint8_t>(s, o);
        for (int bit = 0; bit < 8; ++bit) {
          if ((bits >> bit) & 1) idx.push_back(byte * 8 + bit);
        }
      }
    }
    EXPECT_EQ(idx.size(), n);
    auto& cells = f.bricks[{x, y, z}];
    for (int i : idx) cells[i] = get<std::uint8_t>(s, o);
  }
  EXPECT_EQ(o, s.size()) << "trailing bytes";
  return f;
}

mapping::MapSnapshot sample_map(mapping::OctreeMap& map) {
  // Brick (0,0,0): three occupied cells (a list), one free, one unknown. Brick (2,-1,0): a
  // full wall plane (64 cells: a bitmask). Brick (-3,0,1): only free cells (sent empty).
  map.set(CellKey{1, 2, 3}, 200);
  map.set(CellKey{7, 7, 7}, 129);
  map.set(CellKey{0, 0, 0}, 240);
  map.set(CellKey{4, 4, 4}, 60);
  for (int x = 0; x < 8; ++x) {
    for (int y = 0; y < 8; ++y) map.set(CellKey{16 + x, -8 + y, 5}, 180);
  }
  map.set(CellKey{-24, 0, 8}, 20);
  return map.snapshot();
}

}  // namespace

TEST(ViewerFrames, BricksCarryExactlyTheOccupiedCellsInTheSmallerEncoding) {
  mapping::OctreeMap map;
  const auto snap = sample_map(map);
  viewer::BrickPageRequest req;
  req.reset = true;
  const auto page = viewer::encode_brick_page(snap, req);
  EXPECT_TRUE(page.complete);
  EXPECT_EQ(page.bricks, 3u);
  EXPECT_EQ(page.cells, 3u + 64u);
  const DecodedFrame f = decode(page.bytes);
  EXPECT_EQ(f.kind, 1);
  EXPECT_EQ(f.flags, viewer::kFlagReset | viewer::kFlagComplete);
  EXPECT_EQ(f.version, static_cast<double>(snap.version()));
  const std::map<int, int> first = {{0, 240}, {1 + 2 * 8 + 3 * 64, 200}, {511, 129}};
  EXPECT_EQ(f.bricks.at({0, 0, 0}), first);
  EXPECT_EQ(f.bricks.at({2, -1, 0}).size(), 64u);
  EXPECT_EQ(f.bricks.at({2, -1, 0}).at(5 * 64), 180);
  EXPECT_TRUE(f.bricks.at({-3, 0, 1}).empty()) << "a brick with no occupied cell is sent empty";
  std::multiset<int> encodings(f.encodings.begin(), f.encodings.end());
  EXPECT_EQ(encodings.count(1), 1u) << "the 64-cell brick as a bitmask";
  EXPECT_EQ(encodings.count(0), 2u);
}

TEST(ViewerFrames, PagesResumeAfterTheLastBrickAndChangesAreOnlyWhatChanged) {
  mapping::OctreeMap map;
  for (int b = 0; b < 50; ++b) map.set(CellKey{b * 8, 0, 0}, 200);
  const auto v1 = map.snapshot();
  std::set<int> seen;
  viewer::BrickPageRequest req;
  req.max_bricks = 7;
  int pages = 0;
  while (true) {
    const auto page = viewer::encode_brick_page(v1, req);
    ++pages;
    for (const auto& [key, cells] : decode(page.bytes).bricks) {
      EXPECT_TRUE(seen.insert(std::get<0>(key)).second) << "brick sent twice";
    }
    if (page.complete) break;
    req.after = page.last;
  }
  EXPECT_EQ(seen.size(), 50u);
  EXPECT_EQ(pages, 8);
  map.set(CellKey{8 * 3, 0, 0}, 128 + 1);
  map.set(CellKey{8 * 60, 0, 0}, 250);
  const auto v2 = map.snapshot();
  viewer::BrickPageRequest delta;
  delta.since = v1.version();
  const DecodedFrame f = decode(viewer::encode_brick_page(v2, delta).bytes);
  ASSERT_EQ(f.bricks.size(), 2u);
  EXPECT_EQ(f.bricks.at({3, 0, 0}).at(0), 129);
  EXPECT_EQ(f.bricks.at({60, 0, 0}).at(0), 250);
}

TEST(ViewerFrames, APageStopsBeforeItsByteBound) {
  mapping::OctreeMap map;
  for (int b = 0; b < 40; ++b) {
    for (int i = 0; i < 512; ++i) map.set(CellKey{b * 8 + i % 8, (i / 8) % 8, i / 64}, 200);
  }
  const auto snap = map.snapshot();
  viewer::BrickPageRequest req;
  req.max_bytes = 10'000;
  const auto page = viewer::encode_brick_page(snap, req);
  EXPECT_FALSE(page.complete);
  EXPECT_LE(page.bytes.size(), req.max_bytes);
  EXPECT_GE(page.bricks, 1u);
}

TEST(ViewerFrames, ASliceFrameHasItsHeaderThenTheCells) {
  mapping::Slice s;
  s.width = 3;
  s.height = 2;
  s.cells = {1, 2, 3, 4, 5, 6};
  const std::string f = viewer::encode_slice_frame(s, {{"axis", "z"}, {"width", 3}});
  ASSERT_GE(f.size(), 8u);
  EXPECT_EQ(f[0], 2);
  std::uint32_t len = 0;
  std::memcpy(&len, f.data() + 4, 4);
  EXPECT_EQ(nlohmann::json::parse(f.substr(8, len))["width"], 3);
  EXPECT_EQ(f.substr(8 + len), std::string("\x01\x02\x03\x04\x05\x06"));
}

TEST(ViewerFoxglove, EverySchemaIsJsonSchemaTitledByItsName) {
  for (const auto& t : viewer::foxglove::topics()) {
    const std::string& text = viewer::foxglove::schema(t.schema_name);
    ASSERT_FALSE(text.empty()) << t.schema_name;
    const auto j = nlohmann::json::parse(text);
    EXPECT_EQ(j["title"], t.schema_name);
    EXPECT_EQ(j["type"], "object");
  }
  EXPECT_TRUE(viewer::foxglove::schema("foxglove.Nothing").empty());
  const auto scene =
      nlohmann::json::parse(viewer::foxglove::schema(viewer::foxglove::kSceneUpdate));
  const auto entity = scene["properties"]["entities"]["items"];
  for (const char* k :
       {"timestamp", "frame_id", "id", "lifetime", "frame_locked", "metadata", "arrows", "cubes",
        "spheres", "cylinders", "lines", "triangles", "texts", "models"}) {
    EXPECT_TRUE(std::find(entity["required"].begin(), entity["required"].end(), k) !=
                entity["required"].end())
        << k;
  }
}

TEST(ViewerFoxglove, ThePointCloudHasTheOccupiedCellCentresAndTheirProbability) {
  mapping::OctreeMap map;
  const auto snap = sample_map(map);
  const auto cloud = viewer::foxglove::point_cloud(snap, 1'700'000'000'123'456'789);
  EXPECT_EQ(cloud.points, 3u + 64u);
  EXPECT_EQ(cloud.factor, 1);
  const auto j = nlohmann::json::parse(cloud.json);
  EXPECT_EQ(j["timestamp"]["sec"], 1'700'000'000);
  EXPECT_EQ(j["timestamp"]["nsec"], 123'456'789);
  EXPECT_EQ(j["frame_id"], "map");
  EXPECT_EQ(j["point_stride"], 16);
  const auto data = protocol::api::base64_decode(j["data"].get<std::string>());
  ASSERT_TRUE(data);
  ASSERT_EQ(data->size(), 67u * 16u);
  bool found = false;
  for (std::size_t i = 0; i < 67; ++i) {
    float v[4];
    std::memcpy(v, data->data() + i * 16, 16);
    EXPECT_GT(v[3], 0.5f);
    if (std::abs(v[0] - 0.15f) < 1e-5f && std::abs(v[1] - 0.25f) < 1e-5f &&
        std::abs(v[2] - 0.35f) < 1e-5f) {
      found = true;
      EXPECT_NEAR(v[3], snap.scale().probability(200), 1e-6);
    }
  }
  EXPECT_TRUE(found) << "cell (1,2,3) at its centre (0.15, 0.25, 0.35)";
}

TEST(ViewerFoxglove, AHugeCloudIsCoarsenedToFit) {
  mapping::OctreeMap map;
  for (int x = 0; x < 200; ++x) {
    for (int y = 0; y < 100; ++y) map.set(CellKey{x, y, 0}, 200);
  }
  const auto snap = map.snapshot();
  viewer::foxglove::CloudOptions o;
  o.max_points = 3000;
  const auto cloud = viewer::foxglove::point_cloud(snap, 0, o);
  EXPECT_LE(cloud.points, 3000u);
  EXPECT_GE(cloud.factor, 4);
  EXPECT_GT(cloud.points, 100u);
}

TEST(ViewerFoxglove, ARaisedCancelGivesNoCloudAndAClearOneTheWholeCloud) {
  mapping::OctreeMap map;
  const auto snap = sample_map(map);
  std::atomic<bool> cancel{true};
  viewer::foxglove::CloudOptions o;
  o.cancel = &cancel;
  EXPECT_TRUE(viewer::foxglove::point_cloud(snap, 0, o).json.empty());
  o.max_points = 10;  // the coarsening road gives up too
  EXPECT_TRUE(viewer::foxglove::point_cloud(snap, 0, o).json.empty());
  cancel = false;
  o.max_points = 1'000;
  const auto cloud = viewer::foxglove::point_cloud(snap, 0, o);
  EXPECT_EQ(cloud.points, 67u);
  EXPECT_FALSE(cloud.json.empty());
}

TEST(ViewerFoxglove, TheDepthGridIsThePlanSliceAtTheRovsDepthOrTheBoxsMiddle) {
  mapping::OctreeMap map;  // 0.1 m cells
  // Layer z = 2 (0.2..0.3 m, its centre 0.25 m): two cells.
  map.set(CellKey{0, 0, 2}, 200);
  map.set(CellKey{3, 1, 2}, 200);
  map.set(CellKey{1, 1, 5}, 200);  // layer 5, 0.55 m
  const auto snap = map.snapshot();
  const auto box = mapping::known_cell_box(snap);
  ASSERT_TRUE(box);
  const auto at = [&](std::optional<double> depth) {
    return nlohmann::json::parse(
        viewer::foxglove::depth_grid(snap, *box, depth, 0, 1'000, nullptr));
  };
  // At 0.25 m: layer 2, 4 x 2 cells (x 0..3, y 0..1), the grid's plane at the layer's centre.
  auto j = at(0.25);
  EXPECT_EQ(j["column_count"], 4);
  EXPECT_NEAR(j["pose"]["position"]["z"].get<double>(), 0.25, 1e-9);
  const auto data = protocol::api::base64_decode(j["data"].get<std::string>());
  ASSERT_TRUE(data);
  ASSERT_EQ(data->size(), 8u * 4u);
  float v[8];
  std::memcpy(v, data->data(), sizeof v);
  EXPECT_GT(v[0], 0.5f);          // (0, 0)
  EXPECT_TRUE(std::isnan(v[1]));  // (1, 0) never seen
  EXPECT_GT(v[7], 0.5f);          // (3, 1)
  // No depth: the box's middle (z 0.2..0.6 m: 0.4 m, layer 4, nothing known there but the
  // grid still spans the box). Out of the box: clamped to its last layer (5).
  EXPECT_NEAR(at(std::nullopt)["pose"]["position"]["z"].get<double>(), 0.45, 1e-9);
  EXPECT_NEAR(at(-30.0)["pose"]["position"]["z"].get<double>(), 0.25, 1e-9);
  EXPECT_NEAR(at(30.0)["pose"]["position"]["z"].get<double>(), 0.55, 1e-9);
  // Over the cell bound, or cancelled: nothing.
  EXPECT_TRUE(viewer::foxglove::depth_grid(snap, *box, 0.25, 0, 4, nullptr).empty());
  std::atomic<bool> cancel{true};
  EXPECT_TRUE(viewer::foxglove::depth_grid(snap, *box, 0.25, 0, 1'000, &cancel).empty());
}

TEST(ViewerFoxglove, OrientationAndLocationFix) {
  const auto east = viewer::foxglove::orientation(90, 0, 0);  // body x along local x
  EXPECT_NEAR(east[3], 1.0, 1e-12);
  const auto north = viewer::foxglove::orientation(0, 0, 0);  // a quarter turn about z
  EXPECT_NEAR(north[2], std::sqrt(0.5), 1e-12);
  EXPECT_NEAR(north[3], std::sqrt(0.5), 1e-12);
  const auto fix = viewer::foxglove::location_fix(40.1, -74.2, -3.0, 0.5, 0.2, false, 5);
  EXPECT_EQ(fix["position_covariance_type"], 2);
  EXPECT_DOUBLE_EQ(fix["position_covariance"][0].get<double>(), 0.25);
  EXPECT_NEAR(fix["position_covariance"][8].get<double>(), 0.04, 1e-12);
  EXPECT_EQ(viewer::foxglove::location_fix(1, 2, 3, -1, -1, true, 5)["position_covariance_type"],
            0);
}

TEST(ViewerFoxglove, TheGridIsNanWhereUnknown) {
  mapping::Slice s;
  s.width = 2;
  s.height = 1;
  s.cells = {mapping::kUnknownCell, 240};
  s.pixel_m = 0.1;
  const auto j = nlohmann::json::parse(viewer::foxglove::grid(s, mapping::MapParams{}, 0));
  EXPECT_EQ(j["column_count"], 2);
  EXPECT_EQ(j["row_stride"], 8);
  const auto data = protocol::api::base64_decode(j["data"].get<std::string>());
  ASSERT_TRUE(data && data->size() == 8);
  float v[2];
  std::memcpy(v, data->data(), 8);
  EXPECT_TRUE(std::isnan(v[0]));
  EXPECT_GT(v[1], 0.9f);
}

TEST(ViewerWebFiles, OnlyTheTableIsServedWhateverThePath) {
  test::TempDir dir;
  std::filesystem::create_directories(dir / "web");
  std::filesystem::create_directories(dir / "three/examples/js/controls");
  for (const char* f : {"web/index.html", "web/viewer.js", "three/three.min.js",
                        "three/examples/js/controls/OrbitControls.js"}) {
    std::ofstream(dir / f) << f;
  }
  const viewer::WebFiles files(dir / "web", dir / "three");
  ASSERT_NE(files.find("/"), nullptr);
  EXPECT_EQ(*files.find("/")->body, "web/index.html");
  EXPECT_EQ(*files.find("/viewer.js?v=2")->body, "web/viewer.js");
  EXPECT_EQ(*files.find("/three/OrbitControls.js")->body,
            "three/examples/js/controls/OrbitControls.js");
  for (const char* bad :
       {"/../../etc/passwd", "/three/../../../etc/passwd", "/etc/passwd", "/web/index.html",
        "//viewer.js", "/viewer.js/", "/%2e%2e/etc/passwd", "/three/", "/three/three.js", ""}) {
    EXPECT_EQ(files.find(bad), nullptr) << bad;
  }
  ASSERT_EQ(files.missing().size(), 1u);  // viewer.css
  EXPECT_NE(files.missing()[0].find("viewer.css"), std::string::npos);
}

TEST(ViewerWebFiles, QueryParametersAndTokens) {
  EXPECT_EQ(viewer::query_parameter("/?token=a%20b+c&x=1", "token"), "a b c");
  EXPECT_EQ(viewer::query_parameter("/?x=1&token=t", "token"), "t");
  EXPECT_EQ(viewer::query_parameter("/?tokens=t", "token"), "");
  EXPECT_EQ(viewer::query_parameter("/ws", "token"), "");
  EXPECT_EQ(viewer::query_parameter("/?token=%zz%4", "token"), "%zz%4");
  EXPECT_TRUE(viewer::token_matches("s3cret", "s3cret"));
  EXPECT_FALSE(viewer::token_matches("s3cre", "s3cret"));
  EXPECT_FALSE(viewer::token_matches("s3creT", "s3cret"));
  EXPECT_FALSE(viewer::token_matches("", "s3cret"));
}

TEST(ViewerLiveModel, TheTrackIsBoundedAndTheBeamsAreARing) {
  viewer::LiveModel live(0.1, 100);
  viewer::PoseSample p;
  for (int i = 0; i < 1000; ++i) {
    p.state.position = {i * 0.2, 0, 0};
    live.add_pose(p);
  }
  EXPECT_LE(live.track().size(), 100u);
  EXPECT_GT(live.track_generation(), 1u);
  EXPECT_DOUBLE_EQ(live.track().back().x, 999 * 0.2);
  p.state.position = {999 * 0.2 + 0.01, 0, 0};
  const auto n = live.track().size();
  live.add_pose(p);
  EXPECT_EQ(live.track().size(), n) << "a step under track_step_m adds no point";
  mapping::PlacedRay ray;
  ray.bin_length_m = 0.1;
  ray.intensities.assign(500, 0);
  ray.intensities[250] = 99;
  for (int i = 0; i < 100; ++i) live.add_beam(ray);
  EXPECT_EQ(live.beams().size(), viewer::LiveModel::kMaxBeams);
  EXPECT_EQ(live.beams_since(98).size(), 2u);
  EXPECT_EQ(live.beams_since(0).size(), viewer::LiveModel::kMaxBeams);
  EXPECT_EQ(live.beams().back().profile.size(), viewer::kProfileBins);
  EXPECT_DOUBLE_EQ(live.beams().back().range_m, 50.0);
  EXPECT_EQ(live.beams().back().profile[250 * 64 / 500], 99);
}

TEST(ViewerConfig, HttpDefaultsAndTheTokenRule) {
  auto c = daemon::parse_config("{}");
  ASSERT_TRUE(c) << c.error();
  EXPECT_TRUE(c->api.http.enabled);
  EXPECT_EQ(c->api.http.port, 4731u);
  EXPECT_EQ(c->api.http.bind, "127.0.0.1");
  EXPECT_EQ(c->api.http.update_interval, std::chrono::milliseconds(500));
  EXPECT_TRUE(c->acquisition_log.foxglove);
  auto inherit = daemon::parse_config(R"({"api":{"token":"t1","http":{"bind":"0.0.0.0"}}})");
  ASSERT_TRUE(inherit) << inherit.error();
  EXPECT_EQ(inherit->api.http.token, "t1");
  const auto e = daemon::parse_config(R"({"api":{"http":{"bind":"0.0.0.0"}}})");
  ASSERT_FALSE(e);
  EXPECT_EQ(e.error(),
            "api.http.token: required (here or as api.token) when api.http.bind (0.0.0.0) is not a "
            "loopback address");
  EXPECT_EQ(daemon::parse_config(R"({"api":{"http":{"port":65536}}})").error(),
            "api.http.port: 65536 is out of range (0..65535)");
  EXPECT_EQ(daemon::parse_config(R"({"api":{"http":{"prot":1}}})").error(),
            "api.http.prot: unknown key");
  EXPECT_EQ(daemon::parse_config(R"({"api":{"http":{"update_interval_ms":10}}})").error(),
            "api.http.update_interval_ms: 10 is out of range (50..60000)");
  auto off = daemon::parse_config(R"({"api":{"http":{"enabled":false,"bind":"0.0.0.0"}}})");
  EXPECT_TRUE(off) << "a disabled viewer needs no token";
}

// stop() never waits out a slice: it raises the flag a running job's slice checks, then joins.
// The job waits (a bounded time) for the flag before slicing, so the slice sees it from its
// first row: without the flag it would read its 31 million cells and succeed.
TEST(ViewerWorkThread, StopCancelsTheRunningSlice) {
  mapping::OctreeMap map;
  map.set(CellKey{-2800, -2800, 0}, 200);
  map.set(CellKey{2800, 2800, 0}, 200);
  const mapping::MapSnapshot snap = map.snapshot();
  mapping::WorkThread work;
  work.start();
  std::promise<void> started;
  std::promise<std::string> outcome;
  const std::atomic<bool>* cancel = work.cancel_flag();
  ASSERT_TRUE(work.submit([&, cancel] {
    started.set_value();
    const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(10);
    while (!cancel->load() && std::chrono::steady_clock::now() < until) {
      std::this_thread::sleep_for(std::chrono::milliseconds(1));  // waiting for stop()'s flag
    }
    mapping::SliceRequest req;
    req.position_m = 0.05;
    req.factor = 8;
    req.max_cells = mapping::kMaxServedSliceCells;
    req.cancel = cancel;
    const auto s = mapping::extract_slice(snap, req);
    outcome.set_value(s ? std::string("a slice of ") + std::to_string(s->width) + " pixels"
                        : s.error());
  }));
  started.get_future().wait();
  work.stop();
  EXPECT_EQ(outcome.get_future().get(), "cancelled");
}
