// The thesis's mock particle filter (§4.2, Figure 24): P particle maps, all updated with the
// same survey, resampled after every sweep (each survivor copied as many times as it was drawn).
// The octree copies in O(1) and shares what the copies have in common; the array and OctoMap must
// deep-copy. Time and peak memory for P = 1, 10, 100, 1000; each run in a child process under a
// memory limit, and a run that would not fit is reported, not attempted.
#include <algorithm>
#include <cmath>
#include <memory>
#include <random>
#include <vector>

#include <fmt/format.h>

#include "cavemap/mapping/dense_array_map.hpp"
#include "cavemap/mapping/octree_map.hpp"
#include "map_bench_support.hpp"

namespace cavemap::bench {
namespace {

using mapping::CellKey;
using mapping::DenseArrayMap;

// Resampling with equal weights: P draws with replacement. Maps drawn k times are kept once and
// copied k − 1 times; maps never drawn are deleted first, so a deep-copying baseline frees
// memory before it allocates more (the kindest order for it).
template <class Map, class Copy>
void resample(std::vector<std::unique_ptr<Map>>& maps, std::mt19937& rng, Copy copy) {
  const std::size_t p = maps.size();
  std::vector<std::size_t> drawn(p, 0);
  for (std::size_t i = 0; i < p; ++i) ++drawn[rng() % p];
  for (std::size_t i = 0; i < p; ++i) {
    if (drawn[i] == 0) maps[i].reset();
  }
  std::vector<std::unique_ptr<Map>> next;
  next.reserve(p);
  for (std::size_t i = 0; i < p; ++i) {
    if (drawn[i] == 0) continue;
    for (std::size_t c = 1; c < drawn[i]; ++c) next.push_back(copy(*maps[i]));
    next.push_back(std::move(maps[i]));
  }
  maps = std::move(next);
}

struct Outcome {
  double cpu_s = 0;
  double copy_s = 0;
  std::uint64_t peak_bytes = 0;     // peak resident set growth of the run
  std::uint64_t library_bytes = 0;  // the structure's own count at the end of the last sweep
};

nlohmann::json to_json(const Outcome& o) {
  return {{"cpu_s", o.cpu_s},
          {"copy_s", o.copy_s},
          {"peak_bytes", o.peak_bytes},
          {"library_bytes", o.library_bytes}};
}

template <class Map, class Make, class Copy, class Bytes>
nlohmann::json run_filter(const MapWorkload& w, std::size_t particles, std::size_t sweeps,
                          Make make, Copy copy, Bytes bytes) {
  reset_peak_rss();
  const std::uint64_t base = rss_bytes();
  Outcome o;
  std::mt19937 rng(7);
  std::vector<std::unique_ptr<Map>> maps;
  o.cpu_s = cpu_seconds([&] {
    for (std::size_t i = 0; i < particles; ++i) maps.push_back(make());
    for (std::size_t s = 0; s < sweeps; ++s) {
      for (auto& m : maps) apply_updates(*m, w.per_sweep[s]);
      if (s + 1 == sweeps) o.library_bytes = bytes(maps);
      o.copy_s += cpu_seconds([&] { resample(maps, rng, copy); });
    }
  });
  o.peak_bytes = peak_rss_bytes() - std::min(base, peak_rss_bytes());
  return to_json(o);
}

}  // namespace

CAVEMAP_BENCH(map_particles) {
  const MapWorkload& full = map_workload(ctx);
  // Only the vertical sweeps, in survey order.
  MapWorkload w;
  for (std::size_t i = 0; i < full.survey.size(); ++i) {
    if (full.survey[i].orientation != protocol::SonarOrientation::vertical_athwartships) continue;
    w.per_sweep.push_back(full.per_sweep[i]);
    w.lo = full.lo;
    w.hi = full.hi;
  }
  const std::size_t sweeps =
      std::min<std::size_t>(w.per_sweep.size(), ctx.pick<std::size_t>(1, 4, 8));
  std::uint64_t updates = 0;
  for (std::size_t s = 0; s < sweeps; ++s) updates += w.per_sweep[s].size();
  ctx.note(
      fmt::format("{} vertical sweeps, {} cell updates per particle; resampled after every "
                  "sweep",
                  sweeps, updates));

  // The whole run must stay well inside the machine (shared by other engineers): each child may
  // grow by this much, and a run predicted to need more is not started.
  const std::uint64_t budget = ctx.pick<std::uint64_t>(256, 3072, 5120) << 20;
  const double time_budget = ctx.pick(5.0, 8.0, 240.0);  // CPU seconds per run
  const std::vector<std::size_t> counts = ctx.size() == Size::tiny
                                              ? std::vector<std::size_t>{1, 10}
                                              : std::vector<std::size_t>{1, 10, 100, 1000};
  const CellKey box{w.hi.x - w.lo.x + 1, w.hi.y - w.lo.y + 1, w.hi.z - w.lo.z + 1};
  const double array_bytes = static_cast<double>(box.x) * box.y * box.z;

  struct Kind {
    const char* name;
    std::function<nlohmann::json(std::size_t)> run;
  };
  const std::vector<Kind> kinds = {
      {"octree",
       [&](std::size_t p) {
         return run_filter<mapping::OctreeMap>(
             w, p, sweeps, [] { return std::make_unique<mapping::OctreeMap>(bench_params()); },
             [](const mapping::OctreeMap& m) { return std::make_unique<mapping::OctreeMap>(m); },
             [](const auto&) {
               // Shared nodes counted once: every map's nodes together.
               return static_cast<std::uint64_t>(
                   mapping::octree_detail::live_counters().bytes.load());
             });
       }},
      {"array",
       [&](std::size_t p) {
         return run_filter<DenseArrayMap>(
             w, p, sweeps,
             [&] { return std::make_unique<DenseArrayMap>(bench_params(), w.lo, box); },
             [](const DenseArrayMap& m) { return std::make_unique<DenseArrayMap>(m); },
             [](const auto& maps) {
               std::uint64_t b = 0;
               for (const auto& m : maps) b += m->stats().bytes;
               return b;
             });
       }},
      {"OctoMap",
       [&](std::size_t p) {
         return run_filter<octomap::OcTree>(
             w, p, sweeps,
             [] {
               auto t = std::make_unique<octomap::OcTree>(kBenchResolution);
               configure_octomap(*t);
               return t;
             },
             [](const octomap::OcTree& t) { return std::make_unique<octomap::OcTree>(t); },
             [](const auto& maps) {
               std::uint64_t b = 0;
               for (const auto& t : maps) b += t->memoryUsage();
               return b;
             });
       }},
  };

  for (const Kind& kind : kinds) {
    double last_peak = 0, last_cpu = 0;
    std::size_t last_p = 0;
    bool stopped = false;
    for (const std::size_t p : counts) {
      const std::string label = fmt::format("{} x{}", kind.name, p);
      if (stopped) continue;
      // Predict from the last run (memory and time grow at most linearly with P).
      const double scale = last_p == 0 ? 1.0 : static_cast<double>(p) / static_cast<double>(last_p);
      double predicted = last_peak * scale;
      if (std::string(kind.name) == "array")
        predicted = std::max(predicted, array_bytes * static_cast<double>(p));
      if (predicted > static_cast<double>(budget)) {
        ctx.note(
            fmt::format("{}: not run: would need about {} (budget {}); this is where it runs "
                        "out of memory",
                        label, format_bytes(predicted), format_bytes(static_cast<double>(budget))));
        stopped = true;
        continue;
      }
      if (last_cpu * scale > time_budget) {
        ctx.note(fmt::format("{}: not run: would take about {:.0f} CPU s (budget {:.0f} s)", label,
                             last_cpu * scale, time_budget));
        stopped = true;
        continue;
      }
      const IsolatedResult r = run_isolated(budget, [&] { return kind.run(p); });
      if (r.out_of_memory) {
        ctx.note(fmt::format("{}: out of memory within the {} limit", label,
                             format_bytes(static_cast<double>(budget))));
        stopped = true;
        continue;
      }
      if (!r.ok) {
        ctx.note(fmt::format("{}: failed: {}", label, r.error));
        stopped = true;
        continue;
      }
      const double cpu = r.value["cpu_s"].get<double>();
      const double peak = r.value["peak_bytes"].get<double>();
      ctx.row(label + ": time", cpu, "s",
              fmt::format("{:.2f} s copying; {:.2f} ms per particle-sweep",
                          r.value["copy_s"].get<double>(),
                          cpu / static_cast<double>(p * sweeps) * 1e3));
      ctx.row(label + ": peak memory", peak / (1 << 20), "MiB",
              fmt::format("{} per particle; the structure counts {}",
                          format_bytes(peak / static_cast<double>(p)),
                          format_bytes(r.value["library_bytes"].get<double>())));
      ctx.metric(fmt::format("map_particles_{}_{}_cpu_s", kind.name, p), cpu);
      ctx.metric(fmt::format("map_particles_{}_{}_peak_bytes", kind.name, p), peak);
      last_peak = peak;
      last_cpu = cpu;
      last_p = p;
    }
  }
}

}  // namespace cavemap::bench
