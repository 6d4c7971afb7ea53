// The map's API: the server-side time of a 1000 × 1000 slice (on a still map, against
// the cell-by-cell extraction and against reading the same cells one lookup each from the root;
// and on a busy map, a writer publishing every 10 ms), and the ingest latency (a ray handed to
// the map worker until a published snapshot shows it) with no client and with 50 clients
// watching at 10 Hz.

#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <future>
#include <optional>
#include <thread>

#include <fmt/format.h>
#include <boost/asio/executor_work_guard.hpp>
#include <boost/asio/post.hpp>
#include <boost/asio/steady_timer.hpp>

#include "api_test_client.hpp"
#include "cavemap/daemon/api_server.hpp"
#include "cavemap/daemon/config.hpp"
#include "cavemap/daemon/map_api.hpp"
#include "cavemap/daemon/map_worker.hpp"
#include "cavemap/daemon/watch_hub.hpp"
#include "cavemap/drivers/bus.hpp"
#include "cavemap/drivers/raw_sink.hpp"
#include "cavemap/mapping/map_slice.hpp"
#include "cavemap/mapping/snapshot_slot.hpp"
#include "cavemap/protocol/api/base64.hpp"
#include "daemon_core.hpp"
#include "map_bench_support.hpp"
#include "test_support.hpp"

namespace cavemap::bench {
namespace {

using namespace std::chrono_literals;

}  // namespace

namespace {

// What the query thread does for a SLICE reply (MapApi::on_slice): the known cells' box when the
// snapshot is new to it, the extraction, base64 and the reply line. Returns the line's size.
std::size_t serve_slice(const mapping::MapSnapshot& snap, const mapping::SliceRequest& req,
                        std::optional<mapping::KeyBox>& box, std::uint64_t& box_version) {
  if (box_version != snap.version()) {
    box = mapping::known_cell_box(snap);
    box_version = snap.version();
  }
  auto s = mapping::extract_slice(snap, req, box);
  if (!s) return 0;
  const daemon::MapReply reply{
      {{"class", "SLICE"}, {"width", s->width}, {"height", s->height}, {"encoding", "base64"}},
      protocol::api::base64_encode(s->cells)};
  return daemon::render_reply(reply).size();
}

// 1000 × 1000 cells (100 m × 100 m) centred on the survey, across z at its middle.
mapping::SliceRequest middle_slice(const mapping::KeyBox& box) {
  const double cx = (box.lo.x + box.hi.x) / 2 * kBenchResolution;
  const double cy = (box.lo.y + box.hi.y) / 2 * kBenchResolution;
  mapping::SliceRequest req;
  req.axis = mapping::SliceAxis::z;
  req.position_m = ((box.lo.z + box.hi.z) / 2 + 0.5) * kBenchResolution;
  req.bounds = std::array<double, 4>{cx - 50, cy - 50, cx + 50, cy + 50};
  return req;
}

// The extraction as it was first written, the baseline: every cell through the snapshot's
// accessor (its path cache), row by row, z slices at factor 1 only.
std::vector<std::uint8_t> cell_by_cell_slice(const mapping::MapSnapshot& snap,
                                             const mapping::SliceRequest& req) {
  const auto u0 = static_cast<std::int32_t>(std::floor((*req.bounds)[0] / kBenchResolution));
  const auto v0 = static_cast<std::int32_t>(std::floor((*req.bounds)[1] / kBenchResolution));
  const auto k = static_cast<std::int32_t>(std::floor(req.position_m / kBenchResolution));
  std::vector<std::uint8_t> cells(1000 * 1000);
  auto acc = snap.accessor();
  std::size_t i = 0;
  for (std::int32_t v = v0; v < v0 + 1000; ++v) {
    for (std::int32_t u = u0; u < u0 + 1000; ++u) cells[i++] = acc.get({u, v, k});
  }
  return cells;
}

}  // namespace

CAVEMAP_BENCH(map_api_slice) {
  const MapWorkload& w = map_workload(ctx);
  mapping::MapParams params;
  params.resolution_m = kBenchResolution;
  mapping::OctreeMap map(params);
  for (const auto& sweep : w.per_sweep) apply_updates(map, sweep);
  const mapping::MapSnapshot snap = map.snapshot();
  const auto box = mapping::known_cell_box(snap);
  const mapping::SliceRequest req = middle_slice(*box);
  const int repeats = ctx.pick(2, 10, 30);

  std::vector<double> server_ms;
  std::size_t line_bytes = 0;
  for (int i = 0; i < repeats; ++i) {
    std::optional<mapping::KeyBox> cached = box;
    std::uint64_t cached_version = snap.version();
    server_ms.push_back(
        1e3 * seconds([&] { line_bytes = serve_slice(snap, req, cached, cached_version); }));
  }
  double extract_ms = 1e9, box_ms = 1e9, old_ms = 1e9;
  std::uint64_t differ = 0;
  for (int i = 0; i < repeats; ++i) {
    extract_ms =
        std::min(extract_ms, 1e3 * seconds([&] { (void)mapping::extract_slice(snap, req, box); }));
    box_ms = std::min(box_ms, 1e3 * seconds([&] { (void)mapping::known_cell_box(snap); }));
    std::vector<std::uint8_t> old;
    old_ms = std::min(old_ms, 1e3 * seconds([&] { old = cell_by_cell_slice(snap, req); }));
    if (i == 0) {
      const auto s = mapping::extract_slice(snap, req, box);
      for (std::size_t c = 0; c < old.size(); ++c) differ += s->cells[c] != old[c];
    }
  }
  // Baseline: the same million cells, each looked up from the root (snapshot.get()).
  double naive_ms = 1e9;
  std::uint64_t sink = 0;
  for (int i = 0; i < repeats; ++i) {
    naive_ms = std::min(
        naive_ms, 1e3 * seconds([&] {
                    const auto u0 =
                        static_cast<std::int32_t>(std::floor((*req.bounds)[0] / kBenchResolution));
                    const auto v0 =
                        static_cast<std::int32_t>(std::floor((*req.bounds)[1] / kBenchResolution));
                    const auto k =
                        static_cast<std::int32_t>(std::floor(req.position_m / kBenchResolution));
                    for (std::int32_t v = v0; v < v0 + 1000; ++v) {
                      for (std::int32_t u = u0; u < u0 + 1000; ++u) sink += snap.get({u, v, k});
                    }
                  }));
  }
  const double best = *std::min_element(server_ms.begin(), server_ms.end());
  ctx.row(
      "slice 1000×1000, server side (extract + base64 + JSON), best", best, "ms",
      fmt::format("median {:.2f} ms, reply {:.2f} MB, map {} bricks", percentile(server_ms, 0.5),
                  static_cast<double>(line_bytes) / 1e6, snap.stats().bricks));
  ctx.row("slice 1000×1000, extraction only", extract_ms, "ms",
          "the allocated bricks the plane crosses");
  ctx.row("baseline: the same cells through the accessor, one at a time", old_ms, "ms",
          fmt::format("ratio extraction/baseline {:.3f}; {} cells differ (must be 0)",
                      extract_ms / old_ms, differ));
  ctx.row("baseline: 10^6 lookups from the root", naive_ms, "ms",
          fmt::format("ratio extraction/baseline {:.3f}", extract_ms / naive_ms));
  ctx.row("known cells' box (once per new snapshot)", box_ms, "ms", "");
  ctx.metric("slice_1000_server_ms", best);
  ctx.metric("slice_1000_vs_lookups_ratio", extract_ms / naive_ms);
  ctx.metric("slice_1000_vs_cell_by_cell_ratio", extract_ms / old_ms);
  ctx.metric("slice_1000_cells_differ", static_cast<double>(differ));
  if (sink == 42) ctx.note("");  // keeps the baseline's reads
}

// The same request on a busy map: a writer thread goes on updating the map (the survey's cell
// updates, again and again) and publishes a snapshot every 10 ms, as the map worker does with a
// 10 ms publish interval; every slice reads the latest snapshot, so its known-cell box is
// nearly always computed afresh. Median and p99 over many requests, wall-clock.
CAVEMAP_BENCH(map_api_slice_busy) {
  using namespace std::chrono_literals;
  const MapWorkload& w = map_workload(ctx);
  mapping::MapParams params;
  params.resolution_m = kBenchResolution;
  mapping::OctreeMap map(params);
  for (const auto& sweep : w.per_sweep) apply_updates(map, sweep);
  mapping::SnapshotSlot<mapping::MapSnapshot> slot;
  const mapping::MapSnapshot first = map.snapshot();
  const mapping::SliceRequest req = middle_slice(*mapping::known_cell_box(first));
  slot.publish(first);
  std::atomic<bool> stop{false};
  std::atomic<std::uint64_t> written{0};
  std::thread writer([&] {
    auto next = std::chrono::steady_clock::now();
    while (!stop) {
      for (const auto& sweep : w.per_sweep) {
        // In pieces of 2,000 updates (a few pings), publishing every 10 ms.
        for (std::size_t i = 0; i < sweep.size() && !stop; i += 2000) {
          const std::size_t end = std::min(sweep.size(), i + 2000);
          for (std::size_t j = i; j < end; ++j) map.update(sweep[j].key, sweep[j].delta);
          written += end - i;
          if (std::chrono::steady_clock::now() >= next) {
            slot.publish(map.snapshot());
            next += 10ms;
          }
        }
        if (stop) break;
      }
    }
  });
  const int requests = ctx.pick(5, 200, 1000);
  std::vector<double> ms, cpu_ms;
  std::optional<mapping::KeyBox> box;
  std::uint64_t box_version = 0, fresh_boxes = 0;
  for (int i = 0; i < requests; ++i) {
    const auto snap = slot.latest();
    if (snap->version() != box_version) ++fresh_boxes;
    double wall = 0;
    cpu_ms.push_back(1e3 * cpu_seconds([&] {
                       wall = seconds([&] { (void)serve_slice(*snap, req, box, box_version); });
                     }));
    ms.push_back(1e3 * wall);
    std::this_thread::sleep_for(2ms);  // the map moves on between requests
  }
  stop = true;
  writer.join();
  ctx.row("busy map: slice 1000×1000 server side, median", percentile(ms, 0.5), "ms",
          fmt::format("{} requests, {} on a snapshot new to the server; goal <= 10 ms", requests,
                      fresh_boxes));
  ctx.row("busy map: slice 1000×1000 server side, p99", percentile(ms, 0.99), "ms",
          fmt::format("goal <= 20 ms; max {:.2f} ms; writer made {:.1f} M cell updates meanwhile",
                      *std::max_element(ms.begin(), ms.end()),
                      static_cast<double>(written.load()) / 1e6));
  ctx.row("busy map: the same, the query thread's CPU time, median / p99", percentile(cpu_ms, 0.5),
          "ms",
          fmt::format("p99 {:.2f} ms: wall-clock less the time the machine gave to others",
                      percentile(cpu_ms, 0.99)));
  ctx.metric("slice_1000_busy_median_ms", percentile(ms, 0.5));
  ctx.metric("slice_1000_busy_cpu_median_ms", percentile(cpu_ms, 0.5));
  ctx.metric("slice_1000_busy_cpu_p99_ms", percentile(cpu_ms, 0.99));
  ctx.metric("slice_1000_busy_p99_ms", percentile(ms, 0.99));
}

namespace {

// An in-process daemon core: the API server and hub on a loop thread, the map worker and the
// map API, as cavemapd wires them; a "ping" stream fed at 20 Hz like a sonar's.
struct Core : test::DaemonCore {
  std::unique_ptr<daemon::MapWorker> worker;
  std::unique_ptr<daemon::MapApi> map_api;
  boost::asio::steady_timer ping_timer{io};
  test::TempDir dir;
  int pings = 0;

  Core() {
    config.state_dir = dir.path();
    config.api.port = 0;
    config.api.max_clients = 64;
    config.map.publish_interval = 10ms;
    config.map.save_interval = 3600s;
    // The slice model marks walls from the first ping (the fan model learns the background for
    // 64 pings first); what is measured here is the API, whatever made the cells.
    config.map.beam.shape = mapping::BeamShape::slice;
    make_context();
    watch->add_stream("ping", 20, 5, "pings");
    worker = std::make_unique<daemon::MapWorker>(*context, config.map);
    map_api = std::make_unique<daemon::MapApi>(*context, worker.get());
    map_api->start();
    worker->start();
    tick();
    run_loop();
  }
  void tick() {
    ping_timer.expires_after(50ms);
    ping_timer.async_wait([this](boost::system::error_code ec) {
      if (ec) return;
      // A ping event of a realistic size: 300 bins of intensities.
      watch->publish("ping",
                     {{"class", "HEAD_DATA"}, {"n", pings}, {"bins", std::vector<int>(300, 17)}},
                     std::chrono::steady_clock::now().time_since_epoch().count());
      ++pings;
      tick();
    });
  }
  ~Core() {
    on_loop([this] {
      ping_timer.cancel();
      api->stop();
      map_api->stop();
      return 0;
    });
    worker->stop();
    stop_loop();
  }
};

// Clients that watch the map and ping streams at 10 Hz and read everything, on one thread.
struct Watchers {
  std::vector<int> fds;
  std::atomic<bool> stop{false};
  std::atomic<std::uint64_t> bytes{0};
  std::thread reader;
  Watchers(unsigned port, int n) {
    for (int i = 0; i < n; ++i) {
      auto c = test::ApiTestClient::connect(port, 5s);
      if (!c) continue;
      c->read_json();
      c->request({{"cmd", "watch"}, {"streams", {{"map", 10}, {"ping", 10}}}}, "WATCH");
      clients.push_back(std::move(*c));
    }
    reader = std::thread([this] {
      while (!stop) {
        // 2 ms: the test client rounds its wait down to whole milliseconds, so 1 ms may not look.
        for (auto& c : clients) {
          while (auto j = c.read_json(2ms)) bytes += j->dump().size();
        }
      }
    });
  }
  ~Watchers() {
    stop = true;
    reader.join();
  }
  std::vector<test::ApiTestClient> clients;
};

// Submits one ray at a time and waits for a snapshot that shows its first updated cell.
std::vector<double> ingest_latencies(Core& core, const MapWorkload& w, int trials) {
  std::vector<double> ms;
  const auto& sweeps = w.survey;
  int done = 0;
  for (const auto& sweep : sweeps) {
    for (const auto& ray : sweep.rays) {
      if (done == trials) return ms;
      // The cell this ray changes first, found on a private copy of the published map.
      auto latest = core.worker->snapshot();
      if (!latest) {
        std::this_thread::sleep_for(1ms);
        continue;
      }
      const std::optional<mapping::CellKey> cell = first_cell_changed_by(*latest, ray);
      if (!cell) continue;
      const std::uint8_t before = latest->get(*cell);
      const auto t0 = std::chrono::steady_clock::now();
      core.worker->submit(ray);
      while (true) {
        auto s = core.worker->snapshot();
        if (s->get(*cell) != before) break;
        std::this_thread::sleep_for(100us);
      }
      ms.push_back(
          std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count());
      ++done;
    }
  }
  return ms;
}

}  // namespace

CAVEMAP_BENCH(map_api_ingest_latency) {
  const MapWorkload& w = map_workload(ctx);
  const int trials = ctx.pick(5, 100, 300);
  std::vector<double> idle, loaded;
  std::uint64_t event_bytes = 0;
  {
    Core core;
    idle = ingest_latencies(core, w, trials);
  }
  {
    Core core;
    Watchers watchers(core.port(), ctx.pick(5, 50, 50));
    loaded = ingest_latencies(core, w, trials);
    event_bytes = watchers.bytes;
    std::promise<std::pair<std::uint64_t, std::size_t>> hub;
    boost::asio::post(core.io, [&] {
      hub.set_value({core.watch->events_published(), core.watch->watchers()});
    });
    const auto [published, watching] = hub.get_future().get();
    ctx.note(fmt::format("hub: {} events published to {} watchers", published, watching));
    ctx.note(fmt::format("{} watching clients received {:.2f} MB of events during the run",
                         watchers.clients.size(), static_cast<double>(event_bytes) / 1e6));
  }
  const double m0 = percentile(idle, 0.5), m50 = percentile(loaded, 0.5);
  ctx.row("ingest latency, no clients, median", m0, "ms",
          fmt::format("p95 {:.1f} ms, publish interval 10 ms, {} rays", percentile(idle, 0.95),
                      idle.size()));
  ctx.row(
      "ingest latency, 50 clients watching map+ping at 10 Hz, median", m50, "ms",
      fmt::format("p95 {:.1f} ms; ratio to no clients {:.2f}", percentile(loaded, 0.95), m50 / m0));
  ctx.metric("ingest_latency_ms_0_clients", m0);
  ctx.metric("ingest_latency_ms_50_clients", m50);
  ctx.metric("ingest_latency_ratio_50_to_0", m50 / m0);
}

}  // namespace cavemap::bench
