#include "map_bench_support.hpp"

#include <malloc.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <time.h>

#include <algorithm>
#include <cstdio>
#include <fstream>
#include <functional>
#include <map>
#include <memory>
#include <new>
#include <stdexcept>
#include <string_view>

#include <fmt/format.h>

#include "cavemap/mapping/log_odds.hpp"
#include "cavemap/mapping/octree_map.hpp"

namespace cavemap::bench {

const mapping::BeamModel& bench_beam_model() {
  static const mapping::BeamModel model(mapping::BeamModelParams{}, mapping::LogOddsScale{},
                                        kBenchResolution);
  return model;
}

std::optional<mapping::CellKey> first_cell_changed_by(const mapping::MapSnapshot& latest,
                                                      const mapping::PlacedRay& ray) {
  mapping::OctreeMap probe(latest);
  bench_beam_model().integrate_into(ray, probe);
  std::optional<mapping::CellKey> cell;
  probe.for_each_brick_changed_since(latest.version(), [&](const mapping::BrickView<3>& b) {
    for (int i = 0; i < mapping::OctreeMap::kBrickCells && !cell; ++i) {
      const mapping::CellKey k = mapping::OctreeMap::Geometry::cell_at(b.key, i);
      if (b.cells[i] != latest.get(k)) cell = k;
    }
  });
  return cell;
}

namespace {

test::SurveyOptions bench_survey_options(const Context& ctx) {
  test::SurveyOptions o;
  o.stations = ctx.pick(1, 6, 16);
  o.pings_per_sweep = ctx.pick(40, 200, 200);
  return o;
}

// The counts, the bounding box and the description of a workload whose lists are made.
void summarise(MapWorkload& w, const test::SurveyOptions& o, std::string_view model) {
  bool first = true;
  for (const test::Sweep& s : w.survey) {
    w.rays += s.rays.size();
    for (const auto& r : s.rays) w.bins += r.intensities.size();
  }
  for (const auto& list : w.per_sweep) {
    w.updates += list.size();
    for (const CellUpdate& u : list) {
      if (first) {
        w.lo = w.hi = u.key;
        first = false;
      }
      w.lo = {std::min(w.lo.x, u.key.x), std::min(w.lo.y, u.key.y), std::min(w.lo.z, u.key.z)};
      w.hi = {std::max(w.hi.x, u.key.x), std::max(w.hi.y, u.key.y), std::max(w.hi.z, u.key.z)};
    }
  }
  w.description = fmt::format(
      "{} sweeps x {} pings x {} bins ({:.0f} m range), 0.1 m cells, {}: {} updates, box "
      "{}x{}x{} cells",
      w.survey.size(), o.pings_per_sweep, o.bins, o.bins * o.bin_length_m, model, w.updates,
      w.hi.x - w.lo.x + 1, w.hi.y - w.lo.y + 1, w.hi.z - w.lo.z + 1);
}

// The map the fan model writes through its generic path (get and update: it offers no bricks),
// forwarding to the octree and recording every update that changes something. The model adds
// the first observation's prior to the delta before update(), so the record carries it; a zero
// delta (a prior cancelling an arc's share) is not recorded, as update() does nothing with it.
struct RecordingMap {
  mapping::OctreeMap& map;
  std::vector<CellUpdate>& out;
  [[nodiscard]] std::uint8_t get(mapping::CellKey k) const { return map.get(k); }
  void update(mapping::CellKey k, int delta) {
    if (delta == 0) return;
    if (delta < -128 || delta > 127) throw std::out_of_range("fan model delta beyond 8 bits");
    out.push_back({k, static_cast<std::int8_t>(delta)});
    map.update(k, delta);
  }
};

}  // namespace

mapping::FanModel bench_fan_model() {
  return mapping::FanModel(mapping::FanParams{}, mapping::LogOddsScale{}, kBenchResolution);
}

namespace {

// The workload `cache` holds for the run's size, made by `build` on first use.
const MapWorkload& cached(std::map<Size, std::unique_ptr<MapWorkload>>& cache, const Context& ctx,
                          const std::function<void(MapWorkload&)>& build) {
  auto& slot = cache[ctx.size()];
  if (!slot) {
    slot = std::make_unique<MapWorkload>();
    build(*slot);
  }
  return *slot;
}

}  // namespace

const MapWorkload& map_workload(const Context& ctx) {
  static std::map<Size, std::unique_ptr<MapWorkload>> cache;
  return cached(cache, ctx, [&](MapWorkload& w) {
    const test::SurveyOptions o = bench_survey_options(ctx);
    w.survey = test::make_survey(o);
    const mapping::BeamModel& model = bench_beam_model();
    w.beam_seconds = cpu_seconds([&] {
      for (const test::Sweep& s : w.survey) {
        auto& list = w.per_sweep.emplace_back();
        for (const mapping::PlacedRay& r : s.rays) {
          model.integrate(r, [&](mapping::CellKey k, int d) {
            list.push_back({k, static_cast<std::int8_t>(d)});
          });
        }
      }
    });
    summarise(w, o, "slice model 3 deg");
  });
}

const MapWorkload& fan_workload(const Context& ctx) {
  static std::map<Size, std::unique_ptr<MapWorkload>> cache;
  return cached(cache, ctx, [&](MapWorkload& w) {
    w.survey = map_workload(ctx).survey;
    mapping::FanModel model = bench_fan_model();
    mapping::OctreeMap map(bench_params());
    w.beam_seconds = cpu_seconds([&] {
      for (const test::Sweep& s : w.survey) {
        RecordingMap recorder{map, w.per_sweep.emplace_back()};
        for (const mapping::PlacedRay& r : s.rays) model.integrate_into(r, map, recorder);
      }
    });
    summarise(w, bench_survey_options(ctx), "fan model (defaults)");
  });
}

void configure_octomap(octomap::OcTree& tree) {
  const mapping::LogOddsScale s;
  tree.setClampingThresMin(s.probability(s.clamp_lo));
  tree.setClampingThresMax(s.probability(s.clamp_hi));
}

void apply_updates(octomap::OcTree& tree, const std::vector<CellUpdate>& updates) {
  const auto step = static_cast<float>(mapping::LogOddsScale{}.step);
  for (const CellUpdate& u : updates) {
    tree.updateNode(octomap_key(u.key), static_cast<float>(u.delta) * step, /*lazy_eval=*/true);
  }
}

namespace {

std::uint64_t status_kb(const char* field) {
  std::ifstream in("/proc/self/status");
  const std::string prefix = std::string(field) + ":";
  for (std::string line; std::getline(in, line);) {
    if (line.rfind(prefix, 0) == 0) return std::stoull(line.substr(prefix.size()));
  }
  return 0;
}

}  // namespace

double cpu_seconds(const std::function<void()>& fn) {
  const auto now = [] {
    timespec ts{};
    ::clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
    return static_cast<double>(ts.tv_sec) + static_cast<double>(ts.tv_nsec) * 1e-9;
  };
  const double t0 = now();
  fn();
  return now() - t0;
}

std::uint64_t rss_bytes() {
  return status_kb("VmRSS") * 1024;
}
std::uint64_t peak_rss_bytes() {
  return status_kb("VmHWM") * 1024;
}
void reset_peak_rss() {
  std::ofstream("/proc/self/clear_refs") << "5";
}

IsolatedResult run_isolated(std::uint64_t budget_bytes, const std::function<nlohmann::json()>& fn) {
  IsolatedResult r;
  int fds[2];
  if (::pipe(fds) != 0) {
    r.error = "pipe failed";
    return r;
  }
  // Free memory the parent holds (malloc's free lists, the octree's spare slabs) would be reused
  // by the child without growing its resident set: give it back first, so every structure's
  // peak is measured from the same start.
  ::malloc_trim(0);
  mapping::octree_detail::trim_block_pools();
  std::fflush(stdout);
  const pid_t pid = ::fork();
  if (pid < 0) {
    r.error = "fork failed";
    return r;
  }
  if (pid == 0) {
    ::close(fds[0]);
    const std::uint64_t vm = status_kb("VmSize") * 1024;
    const rlimit limit{vm + budget_bytes, vm + budget_bytes};
    ::setrlimit(RLIMIT_AS, &limit);
    std::string out;
    try {
      out = fn().dump();
    } catch (const std::bad_alloc&) {
      out = R"({"out_of_memory":true})";
    } catch (const std::exception& e) {
      out = nlohmann::json{{"error", e.what()}}.dump();
    }
    std::size_t done = 0;
    while (done < out.size()) {
      const ssize_t n = ::write(fds[1], out.data() + done, out.size() - done);
      if (n <= 0) break;
      done += static_cast<std::size_t>(n);
    }
    ::_exit(0);
  }
  ::close(fds[1]);
  std::string text;
  char buf[4096];
  for (ssize_t n; (n = ::read(fds[0], buf, sizeof buf)) > 0;) {
    text.append(buf, static_cast<std::size_t>(n));
  }
  ::close(fds[0]);
  int status = 0;
  ::waitpid(pid, &status, 0);
  if (WIFSIGNALED(status)) {
    // The kernel's OOM killer, or an abort on allocation failure inside a library.
    r.out_of_memory = WTERMSIG(status) == SIGKILL || WTERMSIG(status) == SIGABRT;
    r.error = fmt::format("child killed by signal {}", WTERMSIG(status));
    return r;
  }
  try {
    r.value = nlohmann::json::parse(text);
  } catch (const std::exception&) {
    r.error = "no result from the child";
    return r;
  }
  if (r.value.contains("out_of_memory")) {
    r.out_of_memory = true;
    return r;
  }
  if (r.value.contains("error")) {
    r.error = r.value["error"].get<std::string>();
    return r;
  }
  r.ok = true;
  return r;
}

std::string format_bytes(double b) {
  if (b >= 1024.0 * 1024 * 1024) return fmt::format("{:.2f} GiB", b / (1024.0 * 1024 * 1024));
  if (b >= 1024.0 * 1024) return fmt::format("{:.1f} MiB", b / (1024.0 * 1024));
  return fmt::format("{:.1f} KiB", b / 1024.0);
}

}  // namespace cavemap::bench
