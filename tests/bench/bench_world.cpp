// The simulated worlds' costs: ray casting, the echo model against the live head it must feed
// (794 bins, 12.8 pings/s at 115200 baud, docs/protocols/seanet.md §12), surface sampling, and the
// accuracy measure. Baselines in the same run: one plain cast per ping (the "laser" model), and the
// accuracy measure's brute-force O(N M) form on a problem small enough for it.
#include <algorithm>
#include <cstdint>
#include <memory>
#include <numbers>
#include <vector>

#include "bench.hpp"
#include "cavemap/sim/world/accuracy.hpp"
#include "cavemap/sim/world/cave_world.hpp"
#include "cavemap/sim/world/echo_model.hpp"
#include "cavemap/sim/world/pool_world.hpp"
#include "cavemap/sim/world/random.hpp"
#include "cavemap/sim/world/survey.hpp"

namespace {

using namespace cavemap::sim::world;
constexpr double kBin = 0.0638;
constexpr std::size_t kBins = 794;
constexpr double kLivePingsPerS = 12.77;  // the 2017 Micron DST at 115200 baud

struct Scene {
  const char* name;
  const World* world;
  HeadFrame head;
};

// Pings per second for a head sweeping full turns at 1.8 degrees (64 bearing units) a ping.
double echo_rate(const Scene& s, const EchoModel& m, int pings, EchoStats* total) {
  std::vector<std::uint8_t> out(kBins);
  volatile std::uint8_t sink = 0;
  const double secs = cavemap::bench::seconds([&] {
    for (int p = 0; p < pings; ++p) {
      const double angle = (p % 200) * 2.0 * std::numbers::pi / 200.0;
      EchoStats st;
      m.render(*s.world, beam_at(s.head, angle), {kBins, kBin, static_cast<std::uint64_t>(p)}, out,
               &st);
      total->rays += st.rays;
      total->ghost_rays += st.ghost_rays;
      total->trace_steps += st.trace_steps;
      sink = out[100];
    }
  });
  (void)sink;
  return pings / secs;
}

double cast_rate(const Scene& s, int pings, long* steps) {
  volatile double sink = 0.0;
  const double secs = cavemap::bench::seconds([&] {
    for (int p = 0; p < pings; ++p) {
      const double angle = (p % 200) * 2.0 * std::numbers::pi / 200.0;
      const Beam b = beam_at(s.head, angle);
      const auto h = s.world->cast(b.origin, b.direction, kBins * kBin);
      *steps += World::last_cast_steps();
      sink = h ? h->range_m : 0.0;
    }
  });
  (void)sink;
  return pings / secs;
}

}  // namespace

CAVEMAP_BENCH(world_echo) {
  const PoolWorld pool;
  const CaveWorld cave;
  const Survey ps = pool_survey(pool);
  const Survey cs = cave_survey(cave);
  const auto head_of = [](const Survey& s, const char* set, int i) {
    for (const Station& st : s.stations())
      if (st.set == set && st.index_in_set == i) return s.head_at(st.scan_start_s + 1.0);
    return s.head_at(0.0);
  };
  const Scene scenes[] = {
      {"pool, horizontal, landed", &pool, head_of(ps, "horizontal", 3)},
      {"pool, vertical, landed", &pool, head_of(ps, "vertical", 3)},
      {"cave, horizontal, landed", &cave, head_of(cs, "horizontal-landed", 3)},
      {"cave, vertical, hovering", &cave, head_of(cs, "vertical-1", 6)},
  };
  const int pings = ctx.pick(20, 400, 2000);
  const EchoModel model;
  double worst = 1e30;
  for (const Scene& s : scenes) {
    long steps = 0;
    const double base = cast_rate(s, pings * 20, &steps);
    EchoStats total;
    const double rate = echo_rate(s, model, pings, &total);
    worst = std::min(worst, rate);
    ctx.row(std::string(s.name) + ": one cast per ping (baseline)", base, "pings/s",
            "mean " + std::to_string(steps / (pings * 20)) + " SDF steps");
    ctx.row(std::string(s.name) + ": echo model", rate, "pings/s",
            std::to_string(total.rays / pings) + " sub-rays + " +
                std::to_string(total.ghost_rays / pings) + " mirror rays, " +
                std::to_string(total.trace_steps / pings) + " SDF steps per ping");
    ctx.row(std::string(s.name) + ": echo model / baseline", rate / base, "x");
    ctx.row(std::string(s.name) + ": real-time margin", rate / kLivePingsPerS, "x",
            "vs 12.77 pings/s of 794 bins, one core");
  }
  ctx.metric("world_echo_worst_pings_per_s", worst);
  ctx.metric("world_echo_realtime_margin", worst / kLivePingsPerS);
}

CAVEMAP_BENCH(world_sdf) {
  const PoolWorld pool;
  const CaveWorld cave;
  const long n = ctx.pick(10'000L, 1'000'000L, 5'000'000L);
  for (const World* w : {static_cast<const World*>(&pool), static_cast<const World*>(&cave)}) {
    const Aabb b = w->truth_bounds();
    volatile double sink = 0.0;
    const double secs = cavemap::bench::seconds([&] {
      for (long i = 0; i < n; ++i) {
        const auto u = static_cast<std::uint64_t>(i);
        const Vec3 p{b.lo.x + (b.hi.x - b.lo.x) * unit01(mix64(3 * u)),
                     b.lo.y + (b.hi.y - b.lo.y) * unit01(mix64(3 * u + 1)),
                     b.lo.z + (b.hi.z - b.lo.z) * unit01(mix64(3 * u + 2))};
        sink = w->water_distance(p);
      }
    });
    (void)sink;
    ctx.row(std::string(w->name()) + ": distance evaluations", static_cast<double>(n) / secs / 1e6,
            "M/s", "random points in the truth box");
  }
}

CAVEMAP_BENCH(world_accuracy) {
  const CaveWorld cave;
  const double cell = 0.1;
  const double spacing = ctx.pick(0.5, 0.1, 0.05);
  TruthSurface truth;
  const double sample_s = cavemap::bench::seconds([&] { truth = truth_of(cave, spacing); });
  ctx.row("cave: wall samples at " + std::to_string(spacing) + " m", sample_s, "s",
          std::to_string(truth.samples.size()) + " samples");
  // A map: every sampled point's cell, jittered by up to a cell (some land out of tolerance).
  std::vector<Vec3> cells;
  const std::size_t want = ctx.pick<std::size_t>(20'000, 1'000'000, 3'000'000);
  for (std::size_t i = 0; cells.size() < want; ++i) {
    const Vec3 p = truth.samples[i % truth.samples.size()].point;
    const Vec3 j{normal01(mix64(3 * i)), normal01(mix64(3 * i + 1)), normal01(mix64(3 * i + 2))};
    const Vec3 q = p + j * cell;
    cells.push_back({(std::floor(q.x / cell) + 0.5) * cell, (std::floor(q.y / cell) + 0.5) * cell,
                     (std::floor(q.z / cell) + 0.5) * cell});
  }
  AccuracyReport r;
  const double secs = cavemap::bench::seconds([&] { r = *measure_accuracy(truth, cells, cell); });
  ctx.row("spatial hash: " + std::to_string(cells.size()) + " cells x " +
              std::to_string(truth.samples.size()) + " samples",
          secs, "s",
          "coverage " + std::to_string(r.coverage) + ", precision " + std::to_string(r.precision));
  ctx.row("spatial hash throughput",
          static_cast<double>(cells.size() + truth.samples.size()) / secs / 1e6, "M items/s");
  // Baseline: brute force on a slice small enough for it, and the hash on the same slice.
  const std::size_t m = ctx.pick<std::size_t>(500, 20000, 40000);
  TruthSurface small = truth;
  small.samples.resize(std::min(m, small.samples.size()));
  small.distance = [](Vec3) { return 0.0; };  // coverage against coverage: precision is free
  const std::vector<Vec3> few(cells.begin(), cells.begin() + static_cast<long>(m));
  std::size_t covered = 0;
  const double brute = cavemap::bench::seconds([&] {
    const double tol2 = 4.0 * cell * cell;
    for (const SurfaceSample& s : small.samples) {
      for (const Vec3& c : few) {
        const Vec3 d = c - s.point;
        if (cavemap::mapping::dot(d, d) <= tol2) {
          ++covered;
          break;
        }
      }
    }
  });
  const double hashed = cavemap::bench::seconds([&] { (void)measure_accuracy(small, few, cell); });
  ctx.row("brute force O(N M), coverage only: " + std::to_string(m) + " x " + std::to_string(m),
          brute, "s", "baseline");
  ctx.row("spatial hash, same input", hashed, "s");
  ctx.row("brute force / spatial hash, same input", brute / hashed, "x");
  ctx.metric("world_accuracy_items_per_s",
             static_cast<double>(cells.size() + truth.samples.size()) / secs);
}
