// The live viewer: the first load of a map of a million occupied cells in headless Chromium
// (bytes sent, time until drawn; against the bytes the JSON API's `changes` mirror would send),
// and the delay from a ray handed to the map worker until its brick reaches a page (median, p99;
// against the map's own ingest latency, a ray until a published snapshot shows it).

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstring>
#include <future>
#include <map>
#include <mutex>
#include <numbers>
#include <random>
#include <thread>

#include <fmt/format.h>
#include <boost/asio/connect.hpp>
#include <boost/asio/ip/tcp.hpp>
#include <boost/asio/post.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/websocket.hpp>

#include "bench.hpp"
#include "cavemap/daemon/map_worker.hpp"
#include "cavemap/mapping/beam_model.hpp"
#include "cavemap/sim/child_process.hpp"
#include "cavemap/viewer/page_frames.hpp"
#include "cavemap/viewer/viewer_server.hpp"
#include "daemon_core.hpp"
#include "map_bench_support.hpp"
#include "test_support.hpp"

namespace cavemap::bench {
namespace {

using namespace std::chrono_literals;
namespace beast = boost::beast;
namespace websocket = beast::websocket;
using tcp = boost::asio::ip::tcp;
using Clock = std::chrono::steady_clock;

// A cave passage along x: one-cell-thick walls of a tube of radius `r` metres, `cells` occupied.
mapping::MapSnapshot tube_map(std::size_t cells, double r) {
  mapping::OctreeMap map;
  const double res = map.resolution();
  const int around = static_cast<int>(2 * std::numbers::pi * r / res);
  std::size_t n = 0;
  for (int x = 0; n < cells; ++x) {
    for (int a = 0; a < around && n < cells; ++a) {
      const double t = 2 * std::numbers::pi * a / around;
      const mapping::CellKey k{x, static_cast<std::int32_t>(std::lround(r * std::cos(t) / res)),
                               static_cast<std::int32_t>(std::lround(r * std::sin(t) / res))};
      if (map.get(k) != mapping::kUnknownCell) continue;
      map.set(k, static_cast<std::uint8_t>(170 + (a % 60)));
      ++n;
    }
  }
  return map.snapshot();
}

// What the JSON API's mirror (`changes`, docs/api.md) sends for the same map: every brick as
// base64 of its 512 cells with its key and version.
std::size_t changes_mirror_bytes(const mapping::MapSnapshot& snap) {
  std::size_t bytes = 0;
  snap.for_each_brick([&](const auto&) { bytes += (512 + 2) / 3 * 4 + 96; });
  return bytes;
}

// A page's WebSocket, read on its own thread: when each brick last arrived, and in which map
// version.
class PageClient {
 public:
  explicit PageClient(unsigned port) : ws_(io_) {
    tcp::resolver resolver(io_);
    boost::asio::connect(ws_.next_layer(), resolver.resolve("127.0.0.1", std::to_string(port)));
    ws_.handshake("127.0.0.1", "/ws");
    reader_ = std::thread([this] { run(); });
  }
  ~PageClient() {
    stop_ = true;
    beast::error_code ec;
    ws_.next_layer().shutdown(tcp::socket::shutdown_both, ec);
    ws_.next_layer().close(ec);
    reader_.join();
  }
  // The arrival time of a frame of at least `version` holding brick `key`, if one came.
  std::optional<Clock::time_point> arrival(mapping::BrickKey key, std::uint64_t version) {
    std::lock_guard lock(mutex_);
    const auto it = seen_.find({key.x, key.y, key.z});
    if (it == seen_.end() || it->second.version < version) return std::nullopt;
    return it->second.at;
  }
  [[nodiscard]] std::uint64_t bytes() const { return bytes_; }
  [[nodiscard]] bool complete() const { return complete_; }

 private:
  struct Seen {
    std::uint64_t version;
    Clock::time_point at;
  };
  void run() {
    beast::flat_buffer buffer;
    while (!stop_) {
      beast::error_code ec;
      ws_.read(buffer, ec);
      if (ec) return;
      const auto now = Clock::now();
      const auto data = buffer.cdata();
      const auto* p = static_cast<const std::uint8_t*>(data.data());
      bytes_ += data.size();
      if (!ws_.got_text() && data.size() >= viewer::kFrameHeaderBytes && p[0] == 1) {
        std::uint32_t count = 0;
        double version = 0;
        std::memcpy(&count, p + 4, 4);
        std::memcpy(&version, p + 8, 8);
        if (p[1] & viewer::kFlagComplete) complete_ = true;
        std::size_t o = viewer::kFrameHeaderBytes;
        std::lock_guard lock(mutex_);
        for (std::uint32_t b = 0; b < count && o + 16 <= data.size(); ++b) {
          std::int32_t k[3];
          std::uint16_t n = 0;
          std::memcpy(k, p + o, 12);
          std::memcpy(&n, p + o + 12, 2);
          const bool mask = p[o + 14] == 1;
          o += 16 + (mask ? 64u : 2u * n) + n;
          seen_[{k[0], k[1], k[2]}] = Seen{static_cast<std::uint64_t>(version), now};
        }
      }
      buffer.consume(buffer.size());
    }
  }

  boost::asio::io_context io_;
  websocket::stream<tcp::socket> ws_;
  std::thread reader_;
  std::atomic<bool> stop_{false};
  std::atomic<std::uint64_t> bytes_{0};
  std::atomic<bool> complete_{false};
  std::mutex mutex_;
  std::map<std::tuple<int, int, int>, Seen> seen_;
};

// cavemapd's map worker and the viewer on an in-process loop, with the daemon's defaults
// (publish every 250 ms, a page's changes every 500 ms).
struct Core : test::DaemonCore {
  std::unique_ptr<daemon::MapWorker> worker;
  viewer::LiveModel live;
  std::unique_ptr<viewer::ViewerServer> server;
  test::TempDir dir;

  Core() {
    config.state_dir = dir.path();
    config.api.port = 0;
    config.api.http.port = 0;
    config.map.save_interval = 3600s;
    // The slice model marks walls from the first ping (the fan model learns the background for
    // 64 pings first); what is measured here is the API, whatever made the cells.
    config.map.beam.shape = mapping::BeamShape::slice;
    make_context();
    worker = std::make_unique<daemon::MapWorker>(*context, config.map);
    viewer::ViewerSources sources;
    sources.map = [w = worker.get()] { return w->snapshot(); };
    server = std::make_unique<viewer::ViewerServer>(io, config.api.http, std::move(sources), live);
    worker->start();
    server->start();
    run_loop();
  }
  ~Core() {
    on_loop([this] {
      server->stop();
      api->stop();
      return 0;
    });
    worker->stop();
    stop_loop();
  }
};

struct Latencies {
  std::vector<double> to_snapshot_ms, to_page_ms;
};

// One ray at a time: the cell it changes first, when a published snapshot first shows it, and
// when the page first gets that brick in a frame of that version or later.
Latencies ray_latencies(Core& core, PageClient& page, const MapWorkload& w, int trials) {
  Latencies out;
  std::mt19937 random(20);
  std::uniform_int_distribution<int> jitter(0, 600);
  int done = 0;
  for (const auto& sweep : w.survey) {
    for (const auto& ray : sweep.rays) {
      if (done == trials) return out;
      auto latest = core.worker->snapshot();
      if (!latest) {
        std::this_thread::sleep_for(5ms);
        continue;
      }
      const std::optional<mapping::CellKey> cell = first_cell_changed_by(*latest, ray);
      if (!cell) continue;
      const std::uint8_t before = latest->get(*cell);
      const auto key = mapping::OctreeMap::Geometry::brick_of(*cell);
      // Rays arrive at any moment of the page's update cycle, not right after a round began:
      // a pause of a random part of the cycle before each (a fixed seed: the same run twice).
      std::this_thread::sleep_for(std::chrono::milliseconds(jitter(random)));
      const auto t0 = Clock::now();
      core.worker->submit(ray);
      std::uint64_t version = 0;
      while (Clock::now() - t0 < 10s) {
        auto s = core.worker->snapshot();
        if (s->get(*cell) != before) {
          version = s->version();
          break;
        }
        std::this_thread::sleep_for(200us);
      }
      if (version == 0) continue;
      out.to_snapshot_ms.push_back(
          std::chrono::duration<double, std::milli>(Clock::now() - t0).count());
      std::optional<Clock::time_point> at;
      while (!(at = page.arrival(key, version)) && Clock::now() - t0 < 10s) {
        std::this_thread::sleep_for(200us);
      }
      if (!at) continue;
      out.to_page_ms.push_back(std::chrono::duration<double, std::milli>(*at - t0).count());
      ++done;
    }
  }
  return out;
}

}  // namespace

CAVEMAP_BENCH(viewer_ray_to_page) {
  const MapWorkload& w = map_workload(ctx);
  const int trials = ctx.pick(3, 20, 80);
  Core core;
  const unsigned port = core.on_loop([&] { return static_cast<unsigned>(core.server->port()); });
  PageClient page(port);
  for (const auto end = Clock::now() + 5s; !core.worker->snapshot() && Clock::now() < end;) {
    std::this_thread::sleep_for(5ms);
  }
  const Latencies l = ray_latencies(core, page, w, trials);
  if (l.to_page_ms.empty()) {
    ctx.note("no ray reached the page");
    return;
  }
  const double snap_median = percentile(l.to_snapshot_ms, 0.5);
  const double page_median = percentile(l.to_page_ms, 0.5);
  ctx.row("ray to the page, median", page_median, "ms",
          fmt::format("p99 {:.0f} ms, {} rays; defaults: publish 250 ms, page changes 500 ms",
                      percentile(l.to_page_ms, 0.99), l.to_page_ms.size()));
  ctx.row("baseline: ray to a published snapshot, median", snap_median, "ms",
          fmt::format("p99 {:.0f} ms; ratio page/snapshot {:.0f}; the page's share is its "
                      "update interval (500 ms)",
                      percentile(l.to_snapshot_ms, 0.99), page_median / snap_median));
  ctx.metric("viewer_ray_to_page_median_ms", page_median);
  ctx.metric("viewer_ray_to_page_p99_ms", percentile(l.to_page_ms, 0.99));
  ctx.metric("viewer_ray_to_page_vs_snapshot_ratio", page_median / snap_median);
}

CAVEMAP_BENCH(viewer_first_load) {
  const std::size_t cells = ctx.pick<std::size_t>(20'000, 200'000, 1'000'000);
  const auto snap = std::make_shared<const mapping::MapSnapshot>(tube_map(cells, 5.0));
  const std::size_t bricks = snap->stats().bricks;
  const std::size_t mirror = changes_mirror_bytes(*snap);
  // The bytes of the page's frames, encoded here as the server does (pages of 2048 bricks).
  std::size_t frames = 0;
  const auto t0 = Clock::now();
  viewer::BrickPageRequest req;
  while (true) {
    const auto page = viewer::encode_brick_page(*snap, req);
    frames += page.bytes.size();
    if (page.complete) break;
    req.after = page.last;
  }
  const double encode_ms = std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
  ctx.row("first load, bytes", static_cast<double>(frames) / 1e6, "MB",
          fmt::format("{} occupied cells in {} bricks; {:.2f} bytes a cell; JSON changes mirror "
                      "{:.1f} MB, ratio {:.2f}",
                      cells, bricks, static_cast<double>(frames) / static_cast<double>(cells),
                      static_cast<double>(mirror) / 1e6,
                      static_cast<double>(frames) / static_cast<double>(mirror)));
  ctx.row("first load, server-side encoding", encode_ms, "ms", "every page, one thread");
  ctx.metric("viewer_first_load_mb", static_cast<double>(frames) / 1e6);
  ctx.metric("viewer_first_load_vs_changes_ratio",
             static_cast<double>(frames) / static_cast<double>(mirror));

  // The page itself in Debian's Chromium (headless, software GL): bytes received, and time
  // from opening the page until the whole map is drawn.
  const std::filesystem::path node = "/usr/bin/node";
  const std::filesystem::path script = test::source_dir() / "tests/node/viewer_page.mjs";
  if (!std::filesystem::exists(node) || !std::filesystem::exists("/usr/bin/chromium") ||
      !std::filesystem::exists(test::source_dir() / "tests/node/node_modules/playwright-core")) {
    ctx.note("the browser part needs node, chromium and tests/node's packages (./setup.sh deps)");
    return;
  }
  boost::asio::io_context io;
  viewer::HttpConfig http;
  http.port = 0;
  viewer::ViewerSources sources;
  sources.map = [snap] { return snap; };
  const viewer::LiveModel live;
  viewer::ViewerServer server(io, http, std::move(sources), live);
  server.start();
  std::thread loop([&] { io.run(); });
  test::TempDir dir;
  auto child = sim::ChildProcess::spawn(
      {node.string(), script.string(), fmt::format("http://127.0.0.1:{}/", server.port()),
       (dir / "shot.png").string(), "120000", "--no-rov"},
      {}, dir / "page.out");
  std::optional<int> rc;
  if (child) rc = child->wait_for(180s);
  boost::asio::post(io, [&] {
    server.stop();
    io.stop();
  });
  loop.join();
  const std::string out = test::read_file(dir / "page.out");
  const auto j =
      nlohmann::json::parse(out.substr(out.rfind('{', out.rfind("\"url\""))), nullptr, false);
  if (!rc || *rc != 0 || j.is_discarded() || !j.contains("stats")) {
    ctx.note("the browser did not load the map: " + out.substr(0, 400));
    return;
  }
  const auto& s = j["stats"];
  ctx.row("first load in Chromium, until drawn", s["drawnMs"].get<double>(), "ms",
          fmt::format("{:.1f} MB received, {} cells; loaded (all frames) at {:.0f} ms",
                      s["bytes"].get<double>() / 1e6, s["cells"].get<std::uint64_t>(),
                      s["loadMs"].get<double>()));
  ctx.metric("viewer_first_load_drawn_ms", s["drawnMs"].get<double>());
}

}  // namespace cavemap::bench
