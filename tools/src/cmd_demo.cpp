// cavemap demo: the main job with no hardware.
//
// A simulated survey (`cavemap sim`, a child process: the four devices on pseudo-terminals) and
// a real cavemapd (another child) on a configuration generated for those ptys. The demo shows
// progress from the daemon's STATUS, restarts the daemon with the new sonar mounting when the
// survey remounts the head (as a crew would: one configuration per mounting), and at the end
// writes slices, point clouds, the acquisition log and a summary with the map's accuracy against
// the world's ground truth into the output folder. docs/accuracy.md describes the measure.

#include <signal.h>
#include <sys/resource.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <atomic>
#include <chrono>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <future>
#include <iterator>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <thread>
#include <utility>

#include <fmt/format.h>
#include <fmt/ranges.h>
#include <nlohmann/json.hpp>

#include "api_client.hpp"
#include "cavemap/mapping/map_file.hpp"
#include "cavemap/sim/child_process.hpp"
#include "cavemap/sim/daemon_port.hpp"
#include "cavemap/sim/world/map_accuracy.hpp"
#include "cavemap/sim/world/survey_run.hpp"
#include "cavemap/sim/world/visibility.hpp"
#include "densest_layer.hpp"
#include "subcommands.hpp"

namespace cavemap::tools {
namespace {

namespace fs = std::filesystem;
namespace sw = sim::world;
using namespace std::chrono_literals;
using Clock = std::chrono::steady_clock;

struct DemoOptions {
  std::string out = "cavemap-demo";
  std::string world = "pool";
  std::string survey = "short";
  double speed = 0.0;  // 0: the world's default
  std::uint64_t seed = 1;
  double noise = 1.0;
  double position_noise = 1.0;
  double config_sigma_scale = 1.0;
  std::string tether = "relative";
  // The daemon's live localisation (docs/localisation.md): "off", or the method it runs.
  std::string localise = "off";
  bool no_refine = false;  // skip the maps re-made from the logs after the survey
  bool json = false;
  bool quiet = false;
};

// Defaults that keep the short surveys to about two minutes (7.3 min of pool survey at 4x,
// 25.5 min of cave survey at 12x); the head pings `speed` times as fast, which the echo model
// affords with a wide margin (docs/worlds.md: 26x real time in the cave's worst case).
double default_speed(const std::string& world) {
  return world == "cave" ? 12.0 : 4.0;
}

fs::path find_sibling(const std::string& name) {
  const fs::path beside = sim::executable_dir() / name;
  if (fs::exists(beside)) return beside;
  for (const char* dir : {"/usr/sbin", "/usr/local/sbin", "/usr/bin", "/usr/local/bin"}) {
    if (fs::exists(fs::path(dir) / name)) return fs::path(dir) / name;
  }
  throw CommandError(
      fmt::format("cannot find {} (looked beside cavemap and in the bin directories)", name));
}

void write_json(const fs::path& path, const nlohmann::json& j) {
  std::ofstream out(path);
  out << j.dump(2) << '\n';
  if (!out) throw CommandError(fmt::format("{}: cannot write", path.string()));
}

// One cavemapd at a time, on one generated configuration; its output appended to one file.
class Daemon {
 public:
  Daemon(fs::path program, fs::path state_dir, fs::path output)
      : program_(std::move(program)),
        state_dir_(std::move(state_dir)),
        output_(std::move(output)) {}

  // On a port the kernel chooses, which the daemon tells in its state directory (docs/api.md,
  // "Which port"): nothing else can take it between our choosing and its binding.
  void start(const fs::path& config) {
    sim::forget_api_port(state_dir_);
    std::error_code ec;
    const auto size = fs::file_size(output_, ec);
    journal_start_ = ec ? 0 : size;  // the journal is appended to, run after run
    auto child = sim::ChildProcess::spawn({program_.string(), "--config", config.string(),
                                           "--state-dir", state_dir_.string(), "--api-port", "0"},
                                          {}, output_);
    if (!child) throw CommandError(child.error());
    child_.emplace(std::move(*child));
    const auto port = sim::wait_for_api_port(*child_, state_dir_, 15s);
    if (!port) throw CommandError(fmt::format("{} (see {})", port.error(), output_.string()));
    port_ = *port;
    const auto deadline = Clock::now() + 15s;
    while (!client_) {
      if (auto rc = child_->wait_for(0ms)) {
        throw CommandError(
            fmt::format("cavemapd exited with code {} (see {})", *rc, output_.string()));
      }
      try {
        client_ = std::make_unique<ApiClient>(ApiEndpoint{"127.0.0.1", port_, "", ""});
      } catch (const CommandError&) {
        if (Clock::now() > deadline) throw;
        std::this_thread::sleep_for(100ms);
      }
    }
    ++starts_;
  }

  // The latest STATUS (kept: the summary reports the last one before each stop).
  const nlohmann::json& poll() {
    if (client_) {
      try {
        last_status_ = client_->request({{"cmd", "status"}}, "STATUS");
      } catch (const CommandError&) {
        client_.reset();  // a busy or restarting daemon: try again next time
      }
    }
    return last_status_;
  }

  int stop() {
    if (!child_) return 0;
    poll();
    client_.reset();
    child_->signal(SIGTERM);
    const auto rc = child_->wait_for(30s);
    if (!rc) throw CommandError("cavemapd did not stop within 30 s of SIGTERM");
    child_.reset();
    take_final_counts(last_status_);
    finished_runs_.push_back(last_status_);
    return *rc;
  }
  // The last STATUS of every run that has stopped, in order.
  [[nodiscard]] const std::vector<nlohmann::json>& finished_runs() const { return finished_runs_; }

  [[nodiscard]] bool running() { return child_ && child_->running(); }
  [[nodiscard]] const nlohmann::json& last_status() const { return last_status_; }
  [[nodiscard]] int starts() const { return starts_; }

 private:
  // The last STATUS is read before SIGTERM; on its way out the pose estimator places the pings
  // still waiting for telemetry and the map integrates what is still queued. Their last lines in
  // this run's part of the journal (pose_component.cpp, map_worker.cpp) give the run's totals.
  void take_final_counts(nlohmann::json& status) const {
    std::ifstream in(output_);
    in.seekg(static_cast<std::streamoff>(journal_start_));
    for (std::string line; std::getline(in, line);) {
      unsigned long long placed = 0, unknown = 0, integrated = 0, dropped = 0;
      if (const auto at = line.find("[pose] stopped: ");
          at != std::string::npos &&
          std::sscanf(line.c_str() + at,
                      "[pose] stopped: %*u pings, %llu rays placed, %llu unknown", &placed,
                      &unknown) == 2) {
        status["pose"]["rays"]["placed"] = placed;
        status["pose"]["rays"]["unknown"] = unknown;
      }
      if (const auto at = line.find("map stopped at version ");
          at != std::string::npos &&
          std::sscanf(line.c_str() + at,
                      "map stopped at version %*u, %llu rays integrated, %llu dropped", &integrated,
                      &dropped) == 2) {
        status["map"]["rays"]["integrated"] = integrated;
        status["map"]["rays"]["dropped"] = dropped;
      }
    }
  }

  std::uintmax_t journal_start_ = 0;
  fs::path program_, state_dir_, output_;
  unsigned port_ = 0;
  std::optional<sim::ChildProcess> child_;
  std::unique_ptr<ApiClient> client_;
  nlohmann::json last_status_ = nlohmann::json::object();
  std::vector<nlohmann::json> finished_runs_;
  int starts_ = 0;
};

std::uint64_t counter(const nlohmann::json& j, std::initializer_list<const char*> path) {
  const nlohmann::json* p = &j;
  for (const char* k : path) {
    if (!p->is_object() || !p->contains(k)) return 0;
    p = &(*p)[k];
  }
  return p->is_number() ? p->get<std::uint64_t>() : 0;
}

std::string bar(double fraction, int width) {
  const int n = std::clamp(static_cast<int>(fraction * width + 0.5), 0, width);
  return std::string(static_cast<std::size_t>(n), '#') +
         std::string(static_cast<std::size_t>(width - n), '.');
}

void run_tool(const fs::path& cavemap, std::vector<std::string> args, const fs::path& output,
              std::chrono::seconds timeout = 120s) {
  args.insert(args.begin(), cavemap.string());
  auto child = sim::ChildProcess::spawn(args, {}, output);
  if (!child) throw CommandError(child.error());
  const auto rc = child->wait_for(timeout);
  if (!rc || *rc != 0) {
    throw CommandError(fmt::format("{} failed (see {})", fmt::join(args, " "), output.string()));
  }
}

// The number of filled cells from `cavemap fill --json`'s JSON line (the file has the tool's
// stderr too).
std::uint64_t read_fill_cells(const fs::path& json_file) {
  std::ifstream in(json_file);
  nlohmann::json j;
  for (std::string line; std::getline(in, line);) {
    if (line.starts_with('{')) j = nlohmann::json::parse(line, nullptr, false);
  }
  if (!j.is_object() || !j.contains("cells_filled") || !j["cells_filled"].is_number_unsigned()) {
    throw CommandError(fmt::format("{}: not the JSON of cavemap fill", json_file.string()));
  }
  return j["cells_filled"].get<std::uint64_t>();
}

nlohmann::json accuracy_json(const sw::AccuracyReport& a) {
  nlohmann::json precision_at = nlohmann::json::object();
  for (std::size_t i = 0; i < sw::kPrecisionDistancesM.size(); ++i) {
    precision_at[fmt::format("{}", sw::kPrecisionDistancesM[i])] = a.precision_at[i];
  }
  return {{"coverage", a.coverage},
          {"coverage_in_plane", a.coverage_in_plane},
          {"coverage_fan", a.coverage_fan},
          {"precision", a.precision},
          {"precision_at_m", precision_at},
          {"false_positives",
           {{"above_water", a.false_positives.above_water},
            {"behind_wall", a.false_positives.behind_wall},
            {"open_water", a.false_positives.open_water}}},
          {"tolerance_m", a.tolerance_m},
          {"wall_area_m2", a.wall_area_m2},
          {"in_plane_area_m2", a.in_plane_area_m2},
          {"fan_area_m2", a.fan_area_m2},
          {"covered_area_m2", a.covered_area_m2},
          {"occupied_cells", a.occupied_cells},
          {"precise_cells", a.precise_cells}};
}

// The accuracy report's lines in the demo's summary (docs/accuracy.md explains each).
void print_accuracy(const sw::AccuracyReport& a) {
  std::printf("  coverage  %5.1f %% of %.0f m² of true wall", 100 * a.coverage, a.wall_area_m2);
  if (a.in_plane_area_m2 > 0.0) {
    std::printf(
        "; %5.1f %% of the %.0f m² a scan plane could see, %5.1f %% of the %.0f m² the "
        "fan could",
        100 * a.coverage_in_plane, a.in_plane_area_m2, 100 * a.coverage_fan, a.fan_area_m2);
  }
  std::printf(
      "\n  precision %5.1f %% of %zu occupied cells within %.2f m of a wall (%.1f %% "
      "within %.1f m, %.1f %% within %.1f m)\n",
      100 * a.precision_at[0], a.occupied_cells, sw::kPrecisionDistancesM[0],
      100 * a.precision_at[1], sw::kPrecisionDistancesM[1], 100 * a.precision_at[2],
      sw::kPrecisionDistancesM[2]);
  const sw::FalsePositives& f = a.false_positives;
  std::printf(
      "  wrong cells: %zu above the water, %zu behind a wall or the floor, %zu in open "
      "water\n",
      f.above_water, f.behind_wall, f.open_water);
}

// What the survey could see (visibility.hpp), worked out on a thread of its own at the lowest
// priority while the survey runs, so that it takes only what the simulator and the daemon leave.
// Stopped (and waited for) when the demo ends early.
class VisibilityWork {
 public:
  VisibilityWork(std::shared_ptr<const sw::World> world, std::shared_ptr<const sw::Survey> survey,
                 const sw::TruthSurface& truth) {
    result_ = std::async(std::launch::async, [this, world, survey, &truth] {
      ::setpriority(PRIO_PROCESS, static_cast<id_t>(::gettid()), 19);  // this thread only
      return sw::survey_visibility(world, survey, truth, {}, &cancel_);
    });
  }
  ~VisibilityWork() {
    cancel_ = true;
    if (result_.valid()) result_.wait();
  }
  VisibilityWork(const VisibilityWork&) = delete;
  VisibilityWork& operator=(const VisibilityWork&) = delete;
  std::optional<std::vector<std::uint8_t>> get() { return result_.get(); }

 private:
  std::atomic<bool> cancel_{false};
  std::future<std::optional<std::vector<std::uint8_t>>> result_;
};

// The output folder's layout; a previous demo's results in it are replaced, never mixed with
// this one's.
struct DemoPaths {
  fs::path out, state, logs, ptys;
};

DemoPaths prepare_output(const std::string& folder) {
  DemoPaths p;
  p.out = fs::absolute(folder);
  p.state = p.out / "state";
  p.logs = p.out / "logs";
  p.ptys = p.out / "pty";
  for (const fs::path& d : {p.state, p.logs, p.ptys}) fs::remove_all(d);
  for (const char* f : {"cavemapd.log", "sim.log", "sim-stats.json", "summary.json", "truth.json",
                        "fill.cvm", "map-filled.cvm", "map-filled.ply", "fill.json",
                        "map-refined.cvm", "slice-z-refined.png", "refine.log", "map-graph.cvm",
                        "slice-z-graph.png", "graph.log", "graph.json", "graph-track.csv"}) {
    fs::remove(p.out / f);
  }
  fs::create_directories(p.state);
  fs::create_directories(p.logs);
  return p;
}

sw::SurveyRunOptions survey_options(const DemoOptions& o, const DemoPaths& paths) {
  sw::SurveyRunOptions run;
  run.world = o.world;
  run.survey = o.survey;
  run.pty_dir = paths.ptys;
  run.speed = o.speed;
  run.seed = o.seed;
  run.echo_noise = o.noise;
  run.position_noise = o.position_noise;
  run.config_sigma_scale = o.config_sigma_scale;
  run.tether = o.tether == "absolute" ? sw::TetherMode::absolute : sw::TetherMode::relative;
  return run;
}

// One cavemapd configuration per sonar mounting, all logging into the demo's log folder.
std::vector<fs::path> write_configs(const sw::SurveyRunOptions& run, const sw::World& world,
                                    const std::vector<sw::MountingSpan>& spans,
                                    const DemoPaths& paths, const std::string& localise) {
  std::vector<fs::path> configs;
  for (std::size_t i = 0; i < spans.size(); ++i) {
    nlohmann::json c = sw::daemon_config(run, world, spans[i].mounting);
    c["acquisition_log"]["directory"] = paths.logs.string();
    if (localise != "off") {
      c["localise"]["method"] = localise;
      c["localise"]["live"]["enabled"] = true;
    }
    configs.push_back(paths.out / fmt::format("cavemapd-{}.json", i + 1));
    write_json(configs.back(), c);
  }
  return configs;
}

sim::ChildProcess spawn_simulator(const DemoOptions& o, const fs::path& cavemap,
                                  const DemoPaths& paths) {
  const fs::path& out = paths.out;
  auto sim = sim::ChildProcess::spawn({cavemap.string(),   "sim",
                                       "--world",          o.world,
                                       "--survey",         o.survey,
                                       "--pty-dir",        paths.ptys.string(),
                                       "--speed",          fmt::format("{}", o.speed),
                                       "--seed",           std::to_string(o.seed),
                                       "--noise",          fmt::format("{}", o.noise),
                                       "--position-noise", fmt::format("{}", o.position_noise),
                                       "--tether",         o.tether,
                                       "--truth",          (out / "truth.json").string(),
                                       "--stats",          (out / "sim-stats.json").string(),
                                       "--linger",         "3"},
                                      {}, out / "sim.log");
  if (!sim) throw CommandError(sim.error());
  return std::move(*sim);
}

// The survey's clock is the simulator's: its truth file holds the start time.
std::int64_t wait_for_survey_start(sim::ChildProcess& sim, const fs::path& out) {
  for (const auto deadline = Clock::now() + 30s;;) {
    if (auto rc = sim.wait_for(0ms)) {
      throw CommandError(
          fmt::format("cavemap sim exited with code {} (see {})", *rc, (out / "sim.log").string()));
    }
    std::ifstream in(out / "truth.json");
    const nlohmann::json t = nlohmann::json::parse(in, nullptr, false);
    if (!t.is_discarded() && t.contains("start_steady_ns")) {
      return t["start_steady_ns"].get<std::int64_t>();
    }
    if (Clock::now() > deadline) throw CommandError("cavemap sim did not start within 30 s");
    std::this_thread::sleep_for(100ms);
  }
}

// Follows the survey until the simulator ends: progress from the daemon's STATUS, and a daemon
// restart with the next configuration at each remounting. Returns the devices as they were
// while the survey ran (at the end the simulator has hung up).
nlohmann::json follow_survey(const DemoOptions& o, const DemoPaths& paths, sim::ChildProcess& sim,
                             Daemon& daemon, const std::vector<sw::MountingSpan>& spans,
                             const std::vector<fs::path>& configs, double duration,
                             std::int64_t start_ns) {
  const auto survey_time = [&] {
    const std::int64_t now =
        std::chrono::duration_cast<std::chrono::nanoseconds>(Clock::now().time_since_epoch())
            .count();
    return std::clamp(o.speed * static_cast<double>(now - start_ns) * 1e-9, 0.0, duration);
  };

  const bool tty = ::isatty(STDOUT_FILENO) != 0 && !o.quiet;
  std::size_t span = 0;
  int last_decile = -1;
  // Stop the daemon a little before the head is remounted: the ROV is at the surface then, and
  // no ping should be placed with the old mounting once the head has turned.
  const double restart_lead_s = std::min(o.speed * 1.0, 5.0);
  nlohmann::json live_devices = nlohmann::json::array();
  while (!sim.wait_for(250ms)) {
    const double t = survey_time();
    if (span + 1 < spans.size() && t >= spans[span + 1].start_s - restart_lead_s) {
      ++span;
      if (!o.quiet) {
        std::printf("%s  t=%.0f s: the head is remounted (%s): restarting cavemapd on %s\n",
                    tty ? "\n" : "", t,
                    spans[span].mounting.orientation == protocol::SonarOrientation::horizontal
                        ? "horizontal"
                        : "vertical",
                    configs[span].filename().c_str());
      }
      const int rc = daemon.stop();
      if (rc != 0) throw CommandError(fmt::format("cavemapd exited with code {}", rc));
      daemon.start(configs[span]);
    }
    if (!daemon.running()) {
      throw CommandError(fmt::format("cavemapd stopped unexpectedly (see {})",
                                     (paths.out / "cavemapd.log").string()));
    }
    const nlohmann::json& s = daemon.poll();
    // The devices as they were while the survey ran (at the end the simulator has hung up).
    if (t < duration && s.contains("devices")) live_devices = s["devices"];
    const double f = t / duration;
    std::uint64_t rays = counter(s, {"map", "rays", "integrated"});
    for (const auto& r : daemon.finished_runs()) rays += counter(r, {"map", "rays", "integrated"});
    const std::uint64_t bricks = counter(s, {"map", "bricks"});
    if (tty) {
      std::printf("\r  [%s] %3.0f%%  survey %5.0f/%.0f s  rays %7llu  bricks %6llu ",
                  bar(f, 30).c_str(), 100 * f, t, duration, static_cast<unsigned long long>(rays),
                  static_cast<unsigned long long>(bricks));
      std::fflush(stdout);
    } else if (!o.quiet && static_cast<int>(f * 10) > last_decile) {
      last_decile = static_cast<int>(f * 10);
      std::printf("  %3d%%  survey %5.0f/%.0f s  rays %llu  bricks %llu\n", last_decile * 10, t,
                  duration, static_cast<unsigned long long>(rays),
                  static_cast<unsigned long long>(bricks));
      std::fflush(stdout);
    }
  }
  if (tty) std::printf("\n");
  return live_devices;
}

// `cavemap slice` of a map file through `axis` at `at`, one cell a pixel, as a PNG.
void write_slice(const fs::path& cavemap, const fs::path& map_file, char axis, double at,
                 const fs::path& png, const fs::path& tool_log) {
  run_tool(cavemap,
           {"slice", "--map", map_file.string(), "--axis", std::string(1, axis), "--at",
            fmt::format("{:.3f}", at), "--factor", "1", "-o", png.string()},
           tool_log);
}

// A map file the demo's tools wrote, measured against the ground truth like the live map.
sw::AccuracyReport measure_map_file(const fs::path& map_file, const sw::TruthSurface& truth,
                                    const std::optional<std::vector<std::uint8_t>>& visible,
                                    std::string_view what) {
  auto map = mapping::load_map<mapping::OctreeMap::kBrickLog2>(map_file);
  if (!map) throw CommandError(fmt::format("{}: {}", what, map.error()));
  auto a = sw::map_accuracy(truth, *map, visible ? &*visible : nullptr);
  if (!a) throw CommandError(fmt::format("accuracy of {}: {}", what, a.error()));
  return *a;
}

struct Exports {
  std::vector<std::string> outputs;  // the files written, for the summary
  double slice_z_m = 0.0;            // the height of slice-z.png
};

// The map's exports, as a user makes them: PLY and OctoMap files, and a slice through each
// axis's densest layer.
Exports export_map(const fs::path& cavemap, const fs::path& map_file, const mapping::OctreeMap& map,
                   const fs::path& out) {
  Exports e;
  std::vector<std::string>& outputs = e.outputs;
  const fs::path tool_log = out / "exports.log";
  fs::remove(tool_log);
  for (const char* ext : {"ply", "bt"}) {
    const fs::path p = out / fmt::format("map.{}", ext);
    run_tool(cavemap, {"export", "--map", map_file.string(), "-o", p.string()}, tool_log);
    outputs.push_back(p.filename().string());
  }
  for (const char axis : std::array<char, 3>{'z', 'x', 'y'}) {
    const double at = densest_layer(map, axis, sw::kOccupiedAbove);
    const fs::path p = out / fmt::format("slice-{}.png", axis);
    write_slice(cavemap, map_file, axis, at, p, tool_log);
    outputs.push_back(fmt::format("{} ({} = {:.2f} m)", p.filename().string(), axis, at));
    if (axis == 'z') e.slice_z_m = at;
  }
  return e;
}

struct FillResult {
  sw::AccuracyReport accuracy;
  std::uint64_t cells_filled = 0;
  std::vector<std::string> outputs;
};

// Wall filling, as a user runs it: `cavemap fill` with its defaults writes the fill layer and
// the measured map merged with it; the merged map is measured like the map.
FillResult fill_and_measure(const fs::path& cavemap, const fs::path& map_file,
                            const sw::TruthSurface& truth,
                            const std::optional<std::vector<std::uint8_t>>& visible,
                            const fs::path& out) {
  FillResult r;
  const fs::path fill_file = out / "fill.cvm", merged_file = out / "map-filled.cvm";
  const fs::path fill_json = out / "fill.json";
  run_tool(cavemap,
           {"fill", map_file.string(), "-o", fill_file.string(), "--merged", merged_file.string(),
            "--json"},
           fill_json);
  r.cells_filled = read_fill_cells(fill_json);
  r.accuracy = measure_map_file(merged_file, truth, visible, "the filled map");
  const fs::path ply = out / "map-filled.ply";
  run_tool(cavemap, {"export", "--map", merged_file.string(), "-o", ply.string()},
           out / "exports.log");
  r.outputs = {fill_file.filename().string(), merged_file.filename().string(),
               ply.filename().string()};
  return r;
}

struct RefineResult {
  sw::AccuracyReport accuracy;
  std::vector<std::string> outputs;
};

// The maps a team makes after the dive from the acquisition logs, measured like the live map,
// each with a slice at the live slice-z's height to set beside it:
//   - `cavemap map --refine` over the logged rays: a second pass judged against the first pass's
//     map (docs/map.md, "Refinement"). What the live map cannot do, the second pass can: a wall
//     seen late (the pool's floor from the vertical scans) stops the beams of the pings before.
//   - `cavemap map --localise --refine` with the scan graph (docs/localisation.md, "The scan
//     graph"): the pose estimator re-run from the device bytes, every scan placed against the
//     others, then the same two passes over the re-placed rays.
enum class OfflinePass { refine, scan_graph };

RefineResult offline_and_measure(OfflinePass pass, const fs::path& cavemap,
                                 const std::vector<std::string>& logs, const fs::path& config,
                                 const sw::TruthSurface& truth,
                                 const std::optional<std::vector<std::uint8_t>>& visible,
                                 double slice_z, const fs::path& out) {
  RefineResult r;
  const bool graph = pass == OfflinePass::scan_graph;
  const fs::path map = out / (graph ? "map-graph.cvm" : "map-refined.cvm");
  std::vector<std::string> args{"map"};
  args.insert(args.end(), logs.begin(), logs.end());
  fs::path pass_config = config;
  if (graph) {
    // The generated configuration (its time constants at the survey's speed) with the scan
    // graph as its localisation method.
    // The live filter the survey may have run (--localise) is not this pass's.
    std::ifstream in(config);
    if (!in) throw CommandError(fmt::format("{}: cannot open", config.string()));
    nlohmann::json j = nlohmann::json::parse(in, nullptr, false, /*ignore_comments=*/true);
    if (!j.is_object()) throw CommandError(fmt::format("{}: not valid JSON", config.string()));
    j["localise"]["method"] = "scan_graph";
    j["localise"].erase("live");
    pass_config = out / "graph.json";
    write_json(pass_config, j);
    args.insert(args.end(), {"--localise", "--track", (out / "graph-track.csv").string()});
  }
  args.insert(args.end(),
              {"-o", map.string(), "--config", pass_config.string(), "--refine", "--force"});
  // Two passes over every ray: seconds for the short surveys, a minute or two for the full cave
  // survey's 84,000 pings on a slow machine (the scan graph as long again).
  run_tool(cavemap, args, out / (graph ? "graph.log" : "refine.log"), 900s);
  r.accuracy =
      measure_map_file(map, truth, visible, graph ? "the scan graph's map" : "the refined map");
  const fs::path slice = out / (graph ? "slice-z-graph.png" : "slice-z-refined.png");
  write_slice(cavemap, map, 'z', slice_z, slice, out / "exports.log");
  r.outputs = {map.filename().string(),
               fmt::format("{} (z = {:.2f} m)", slice.filename().string(), slice_z)};
  return r;
}

void print_summary(const nlohmann::json& summary, const DemoOptions& o, const DemoPaths& paths,
                   const mapping::MapStats& ms, const sw::AccuracyReport& acc,
                   const std::optional<FillResult>& fill,
                   const std::optional<RefineResult>& refined,
                   const std::optional<RefineResult>& graph) {
  std::printf("\nDevices (during the survey):\n");
  for (const auto& d : summary["devices"]) {
    std::printf("  %-7s %-14s %-10s %8llu frames, %llu decode errors\n",
                d["name"].get<std::string>().c_str(), d["driver"].get<std::string>().c_str(),
                d["state"].get<std::string>().c_str(), d["frames"].get<unsigned long long>(),
                d["decode_errors"].get<unsigned long long>());
  }
  const nlohmann::json& sonar = summary["simulator"]["sonar"];
  std::printf(
      "Simulated head: %lld pings commanded, %lld sent, %lld lost (%.1f %%: its echo model fell "
      "behind the %gx speed; render %.2f ms a ping on average)\n",
      sonar.value("pings_commanded", 0LL), sonar.value("pings_sent", 0LL),
      sonar.value("pings_lost", 0LL), 100.0 * sonar.value("lost_fraction", 0.0), o.speed,
      sonar.value("render_mean_ms", 0.0));
  std::printf(
      "Rays: %llu placed by the pose estimator (%llu unknown), %llu in the map (%llu "
      "dropped)\n",
      static_cast<unsigned long long>(counter(summary, {"rays", "placed"})),
      static_cast<unsigned long long>(counter(summary, {"rays", "unknown"})),
      static_cast<unsigned long long>(counter(summary, {"rays", "integrated"})),
      static_cast<unsigned long long>(counter(summary, {"rays", "dropped"})));
  std::printf(
      "Map: %.2f m cells, %llu bricks, %llu known cells, %llu occupied; %.1f MiB in "
      "memory, %.1f KiB on disk\n",
      summary["map"]["resolution_m"].get<double>(), static_cast<unsigned long long>(ms.bricks),
      static_cast<unsigned long long>(ms.known_cells),
      static_cast<unsigned long long>(acc.occupied_cells),
      static_cast<double>(ms.bytes) / (1 << 20),
      static_cast<double>(summary["map"]["file_bytes"].get<std::uint64_t>()) / 1024.0);
  std::printf("Accuracy against the ground truth (no wall filling):\n");
  print_accuracy(acc);
  if (fill) {
    std::printf("After wall filling (cavemap fill, its defaults: %llu cells filled):\n",
                static_cast<unsigned long long>(fill->cells_filled));
    print_accuracy(fill->accuracy);
  }
  if (refined) {
    std::printf("Re-mapped from the logs with a second pass (cavemap map --refine):\n");
    print_accuracy(refined->accuracy);
  }
  if (graph) {
    std::printf(
        "Re-placed by the scan graph, then two passes (cavemap map --localise --refine, "
        "localise.method scan_graph):\n");
    print_accuracy(graph->accuracy);
  }
  std::printf("Acquisition log: %zu file(s) in %s\n", summary["logs"].size(), paths.logs.c_str());
  std::printf("Exports (cavemap export, cavemap slice) in %s:\n", paths.out.c_str());
  for (const auto& f : summary["exports"]) std::printf("  %s\n", f.get<std::string>().c_str());
  std::printf("Summary: %s\n", (paths.out / "summary.json").c_str());
}

int run_demo(DemoOptions o) {
  if (o.speed <= 0.0) o.speed = default_speed(o.world);
  const DemoPaths paths = prepare_output(o.out);
  const fs::path& out = paths.out;
  const fs::path cavemap = find_sibling("cavemap");
  const fs::path cavemapd = find_sibling("cavemapd");

  const sw::SurveyRunOptions run = survey_options(o, paths);
  auto world = sw::make_world(run.world, run.seed);
  if (!world) throw CommandError(world.error());
  auto survey = sw::make_survey(**world, run.survey, run.seed);
  if (!survey) throw CommandError(survey.error());
  const double duration = (*survey)->duration_s();
  const std::vector<sw::MountingSpan> spans = sw::mounting_spans(**survey);
  // The ground truth at the map's cells (the generated configuration's resolution_m), and what
  // the survey could see of it, for the accuracy report.
  const double resolution_m =
      sw::daemon_config(run, **world, spans[0].mounting)["map"].value("resolution_m", 0.1);
  const sw::TruthSurface truth = sw::truth_of(**world, resolution_m);
  VisibilityWork visibility(*world, *survey, truth);
  const std::vector<fs::path> configs = write_configs(run, **world, spans, paths, o.localise);

  std::printf(
      "cavemap demo: the %s world, survey \"%s\": %.1f min of survey at %gx real time (about "
      "%.0f s),\n%zu sonar mounting(s), a real cavemapd on simulated devices. Output: %s\n",
      std::string((*world)->name()).c_str(), run.survey.c_str(), duration / 60.0, o.speed,
      duration / o.speed, spans.size(), out.c_str());
  if (o.localise != "off") {
    std::printf("The daemon corrects the pose live against the map (localise.method \"%s\").\n",
                o.localise.c_str());
  }
  std::fflush(stdout);

  Daemon daemon(cavemapd, paths.state, out / "cavemapd.log");
  daemon.start(configs[0]);
  sim::ChildProcess sim = spawn_simulator(o, cavemap, paths);
  const std::int64_t start_ns = wait_for_survey_start(sim, out);
  const nlohmann::json live_devices =
      follow_survey(o, paths, sim, daemon, spans, configs, duration, start_ns);
  const int rc = daemon.stop();
  if (rc != 0) throw CommandError(fmt::format("cavemapd exited with code {}", rc));

  // The results.
  const fs::path map_file = paths.state / "map.cvm";
  auto map = mapping::load_map<mapping::OctreeMap::kBrickLog2>(map_file);
  if (!map) throw CommandError(fmt::format("the daemon's map: {}", map.error()));
  const mapping::MapStats ms = map->stats(true);
  if (!o.quiet) std::printf("measuring the map against the ground truth ...\n");
  std::fflush(stdout);
  if (map->resolution() != resolution_m) {
    throw CommandError(fmt::format("the daemon's map has {} m cells, the configuration said {}",
                                   map->resolution(), resolution_m));
  }
  const std::optional<std::vector<std::uint8_t>> visible = visibility.get();
  auto acc = sw::map_accuracy(truth, *map, visible ? &*visible : nullptr);
  if (!acc) throw CommandError(fmt::format("accuracy: {}", acc.error()));

  std::vector<std::string> outputs;
  std::optional<FillResult> fill;
  double slice_z_m = 0.0;
  if (ms.bricks > 0) {
    Exports exports = export_map(cavemap, map_file, *map, out);
    outputs = std::move(exports.outputs);
    slice_z_m = exports.slice_z_m;
    fill = fill_and_measure(cavemap, map_file, truth, visible, out);
    outputs.insert(outputs.end(), fill->outputs.begin(), fill->outputs.end());
  }
  std::vector<std::string> log_files;
  for (const auto& e : fs::directory_iterator(paths.logs)) {
    if (e.path().extension() == ".mcap") log_files.push_back(e.path().filename().string());
  }
  std::sort(log_files.begin(), log_files.end());
  std::optional<RefineResult> refined, graph;
  if (!o.no_refine && ms.bricks > 0) {
    std::vector<std::string> logs;
    for (const auto& f : log_files) logs.push_back((paths.logs / f).string());
    refined = offline_and_measure(OfflinePass::refine, cavemap, logs, configs[0], truth, visible,
                                  slice_z_m, out);
    outputs.insert(outputs.end(), refined->outputs.begin(), refined->outputs.end());
    graph = offline_and_measure(OfflinePass::scan_graph, cavemap, logs, configs[0], truth, visible,
                                slice_z_m, out);
    outputs.insert(outputs.end(), graph->outputs.begin(), graph->outputs.end());
  }

  nlohmann::json summary;
  summary["world"] = run.world;
  summary["survey"] = run.survey;
  summary["seed"] = o.seed;
  summary["speed"] = o.speed;
  summary["noise"] = o.noise;
  summary["position_noise"] = o.position_noise;
  summary["config_sigma_scale"] = o.config_sigma_scale;
  summary["tether"] = o.tether;
  summary["localise"] = o.localise;
  summary["survey_duration_s"] = duration;
  summary["daemon_starts"] = daemon.starts();
  nlohmann::json devices = nlohmann::json::array();
  {
    for (const auto& d : live_devices) {
      devices.push_back({{"name", d.value("name", "")},
                         {"driver", d.value("driver", "")},
                         {"state", d.value("state", "")},
                         {"frames", d.value("frames", 0)},
                         {"records", d.value("records", 0)},
                         {"decode_errors", d.value("decode_errors", 0)},
                         {"bytes_in", d.value("bytes_in", 0)}});
    }
  }
  summary["devices"] = devices;
  // The simulator's own figures, written when it ended: did the head keep up with the speed?
  {
    std::ifstream in(out / "sim-stats.json");
    const nlohmann::json st = nlohmann::json::parse(in, nullptr, false);
    if (st.is_discarded() || !st.contains("sonar")) {
      throw CommandError(
          fmt::format("cavemap sim wrote no figures (see {})", (out / "sim.log").string()));
    }
    summary["simulator"] = st;
  }
  // Each daemon run counts from zero: the totals add up every run's last STATUS.
  const auto total = [&](std::initializer_list<const char*> path) {
    std::uint64_t n = 0;
    for (const auto& r : daemon.finished_runs()) n += counter(r, path);
    return n;
  };
  summary["rays"] = {{"placed", total({"pose", "rays", "placed"})},
                     {"unknown", total({"pose", "rays", "unknown"})},
                     {"integrated", total({"map", "rays", "integrated"})},
                     {"dropped", total({"map", "rays", "dropped"})}};
  summary["map"] = {{"file", map_file.string()},         {"file_bytes", fs::file_size(map_file)},
                    {"resolution_m", map->resolution()}, {"bricks", ms.bricks},
                    {"known_cells", ms.known_cells},     {"occupied_cells", acc->occupied_cells},
                    {"memory_bytes", ms.bytes}};
  summary["accuracy"] = accuracy_json(*acc);
  summary["accuracy"]["wall_filling"] = false;
  if (fill) {
    summary["accuracy_filled"] = accuracy_json(fill->accuracy);
    summary["accuracy_filled"]["cells_filled"] = fill->cells_filled;
    summary["accuracy_filled"]["wall_filling"] = true;
  }
  if (refined) {
    summary["accuracy_refined"] = accuracy_json(refined->accuracy);
    summary["accuracy_refined"]["wall_filling"] = false;
  }
  if (graph) {
    summary["accuracy_graph"] = accuracy_json(graph->accuracy);
    summary["accuracy_graph"]["wall_filling"] = false;
  }
  summary["logs"] = log_files;
  summary["exports"] = outputs;
  write_json(out / "summary.json", summary);

  if (o.json) {
    std::printf("%s\n", summary.dump(2).c_str());
    return 0;
  }
  print_summary(summary, o, paths, ms, *acc, fill, refined, graph);
  return 0;
}

}  // namespace

void add_demo(CLI::App& app, Action& action) {
  auto* cmd = app.add_subcommand(
      "demo", "the main job with no hardware: a simulated survey mapped by a real cavemapd");
  auto o = std::make_shared<DemoOptions>();
  cmd->add_option("--out", o->out, "output folder")->capture_default_str();
  cmd->add_option("--world", o->world, "pool or cave")
      ->check(CLI::IsMember({"pool", "cave"}))
      ->capture_default_str();
  cmd->add_option("--survey", o->survey, "a survey of the world (see cavemap sim --help)")
      ->capture_default_str();
  cmd->add_option("--speed", o->speed,
                  fmt::format("survey seconds per real second (default: pool {}, cave {})",
                              default_speed("pool"), default_speed("cave")))
      ->check(CLI::Range(0.1, 100.0));
  cmd->add_option("--seed", o->seed, "world detail, motion and device noise")
      ->capture_default_str();
  cmd->add_option("--noise", o->noise, "sonar echo noise level (0 clean, 1 default)")
      ->check(CLI::Range(0.0, 10.0))
      ->capture_default_str();
  cmd->add_option("--position-noise", o->position_noise, "scales the GPS's and tether's errors")
      ->check(CLI::Range(0.0, 10.0))
      ->capture_default_str();
  cmd->add_option("--config-sigma-scale", o->config_sigma_scale,
                  "the daemon's GPS and tether sigma are the simulated errors times this (1 "
                  "default; 0.5 or 2 try a mis-set configuration)")
      ->check(CLI::Range(0.01, 100.0))
      ->capture_default_str();
  cmd->add_option("--tether", o->tether, "relative or absolute")
      ->check(CLI::IsMember({"relative", "absolute"}))
      ->capture_default_str();
  cmd->add_option("--localise", o->localise,
                  "the daemon corrects the pose live against the map with this method "
                  "(docs/localisation.md), or not")
      ->check(CLI::IsMember({"off", "particles", "scan_match", "kalman"}))
      ->capture_default_str();
  cmd->add_flag("--no-refine", o->no_refine,
                "skip the maps re-made from the logs after the survey (cavemap map --refine, and "
                "--localise --refine with the scan graph)");
  cmd->add_flag("--json", o->json, "print the summary as JSON");
  cmd->add_flag("--quiet", o->quiet, "no progress output");
  cmd->callback([&action, o] { action = [o] { return run_demo(*o); }; });
}

}  // namespace cavemap::tools
