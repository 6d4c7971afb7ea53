// The map's part of the live delay: a ray handed to the map worker (MapWorker::submit) until a
// published snapshot holds it, with rays arriving at a sonar's pace and at random moments of
// the publication cycle. The worker with its defaults (publish on change, docs/map.md) against
// the same worker publishing on the former fixed 250 ms interval, in the same run; and what the
// writer's CPU pays for publishing more often. The whole path, ping on a pty to a visible cell,
// is tests/bench/live_delay.sh.

#include <sys/resource.h>

#include <algorithm>
#include <atomic>
#include <random>
#include <thread>

#include <fmt/format.h>

#include "cavemap/daemon/config.hpp"
#include "cavemap/daemon/map_worker.hpp"
#include "daemon_core.hpp"
#include "map_bench_support.hpp"
#include "test_support.hpp"

namespace cavemap::bench {
namespace {

using namespace std::chrono_literals;
using clock = std::chrono::steady_clock;

double process_cpu_s() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  const auto s = [](const timeval& t) {
    return static_cast<double>(t.tv_sec) + static_cast<double>(t.tv_usec) * 1e-6;
  };
  return s(u.ru_utime) + s(u.ru_stime);
}

struct DelayRun {
  std::vector<double> delays_ms;
  double cpu_ms_per_ray = 0;
  std::uint64_t publications = 0;
  std::uint64_t refused = 0;
};

// Rays of the synthetic survey, one every 20-60 ms (a Micron's ping period at short to middle
// ranges) whatever the map does, as a sonar sends them; a second thread polls stats() every
// 200 us and times each ray from its submit() until rays_published counts it.
DelayRun run_delays(const MapWorkload& w, std::optional<std::chrono::milliseconds> fixed_interval,
                    int rays) {
  test::DaemonCore core;
  test::TempDir dir;
  core.config.state_dir = dir.path();
  core.config.api.port = 0;
  core.config.map.save_interval = 3600s;
  if (fixed_interval) core.config.map.publish_interval = *fixed_interval;
  core.make_context();
  daemon::MapWorker worker(*core.context, core.config.map);
  worker.start();
  while (worker.snapshot() == nullptr) std::this_thread::sleep_for(1ms);

  std::vector<const mapping::PlacedRay*> todo;
  for (const auto& sweep : w.survey) {
    for (const auto& ray : sweep.rays) {
      if (static_cast<int>(todo.size()) < rays) todo.push_back(&ray);
    }
  }
  const std::size_t n = todo.size();
  std::vector<clock::time_point> submitted(n), visible(n);
  std::atomic<std::size_t> sent{0};
  const std::uint64_t published0 = worker.stats().rays_published;
  const double cpu0 = process_cpu_s();
  const std::uint64_t pub0 = worker.stats().publications;
  std::thread watcher([&] {
    std::size_t seen = 0;
    const auto give_up = clock::now() + std::chrono::seconds(5 + n);
    while (seen < n && clock::now() < give_up) {
      const std::uint64_t published = worker.stats().rays_published - published0;
      const auto now = clock::now();
      const std::size_t limit = std::min<std::size_t>(published, sent.load());
      for (; seen < limit; ++seen) visible[seen] = now;
      std::this_thread::sleep_for(200us);
    }
  });
  std::mt19937 rng(7);
  std::uniform_int_distribution<int> gap_us(20'000, 60'000);
  auto next = clock::now();
  for (std::size_t i = 0; i < n; ++i) {
    std::this_thread::sleep_until(next);
    submitted[i] = clock::now();
    worker.submit(*todo[i]);
    sent.store(i + 1);
    next += std::chrono::microseconds(gap_us(rng));
  }
  watcher.join();
  DelayRun out;
  out.publications = worker.stats().publications - pub0;
  const std::uint64_t refused = worker.stats().rays_refused;
  worker.stop();
  out.cpu_ms_per_ray =
      1e3 * (process_cpu_s() - cpu0) / static_cast<double>(std::max<std::size_t>(n, 1));
  for (std::size_t i = 0; i < n; ++i) {
    if (visible[i] == clock::time_point{}) continue;  // never published (refused)
    out.delays_ms.push_back(
        std::chrono::duration<double, std::milli>(visible[i] - submitted[i]).count());
  }
  out.refused = refused;
  return out;
}

}  // namespace

CAVEMAP_BENCH(map_publish_delay) {
  const MapWorkload& w = map_workload(ctx);
  const int rays = ctx.pick(10, 200, 600);
  const DelayRun now = run_delays(w, std::nullopt, rays);
  const DelayRun before = run_delays(w, 250ms, rays);
  const double p50 = percentile(now.delays_ms, 0.5), p99 = percentile(now.delays_ms, 0.99);
  const double b50 = percentile(before.delays_ms, 0.5), b99 = percentile(before.delays_ms, 0.99);
  ctx.row("ray submitted -> visible, publish on change, median", p50, "ms",
          fmt::format("p99 {:.1f} ms, {} rays, {} publications", p99, now.delays_ms.size(),
                      now.publications));
  ctx.row("the same, fixed 250 ms publish interval (before), median", b50, "ms",
          fmt::format("p99 {:.1f} ms, {} publications; p99 ratio now/before {:.3f}", b99,
                      before.publications, p99 / std::max(b99, 1e-9)));
  ctx.row("process CPU per ray, publish on change", now.cpu_ms_per_ray, "ms",
          fmt::format("fixed 250 ms: {:.3f} ms; ratio {:.2f} (the same polling thread in both; "
                      "rays refused by the beam model: {}, {})",
                      before.cpu_ms_per_ray, now.cpu_ms_per_ray / before.cpu_ms_per_ray,
                      now.refused, before.refused));
  ctx.metric("map_publish_delay_p50_ms", p50);
  ctx.metric("map_publish_delay_p99_ms", p99);
  ctx.metric("map_publish_delay_p99_ms_fixed_250", b99);
  ctx.metric("map_publish_delay_p99_ratio", p99 / std::max(b99, 1e-9));
}

}  // namespace cavemap::bench
