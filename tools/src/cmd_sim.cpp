// cavemap sim: the four simulated devices on pseudo-terminals, driven by one survey through a
// simulated world (sim/world/survey_run.hpp). A host (cavemapd, or anything that reads serial
// ports) opens DIR/sonar, DIR/rov, DIR/tether and DIR/gps.

#include <unistd.h>

#include <cstdio>
#include <fstream>
#include <memory>

#include <fmt/format.h>
#include <boost/asio/io_context.hpp>
#include <boost/asio/signal_set.hpp>
#include <boost/asio/steady_timer.hpp>

#include "cavemap/sim/world/survey_run.hpp"
#include "subcommands.hpp"

namespace cavemap::tools {
namespace {

namespace fs = std::filesystem;
namespace sw = sim::world;
using namespace std::chrono_literals;

struct SimOptions {
  sw::SurveyRunOptions run;
  std::string tether = "relative";
  std::string truth;
  std::string config_out;
  std::string stats;
  double linger_s = 2.0;
};

void write_json_file(const fs::path& path, const nlohmann::json& j) {
  std::ofstream out(path);
  out << j.dump(2) << '\n';
  if (!out) throw CommandError(fmt::format("{}: cannot write", path.string()));
}

// One configuration per mounting span: FILE, then FILE-2.json, FILE-3.json, ...
fs::path span_config_path(const fs::path& first, std::size_t index) {
  if (index == 0) return first;
  fs::path p = first;
  p.replace_filename(
      fmt::format("{}-{}{}", first.stem().string(), index + 1, first.extension().string()));
  return p;
}

int run_sim(SimOptions o) {
  if (o.tether != "relative" && o.tether != "absolute") {
    throw CommandError(fmt::format("--tether \"{}\" is not relative or absolute", o.tether));
  }
  o.run.tether = o.tether == "relative" ? sw::TetherMode::relative : sw::TetherMode::absolute;
  o.run.pty_dir = fs::absolute(o.run.pty_dir);
  boost::asio::io_context io;
  // Before the first link exists: SIGTERM or SIGINT at any moment ends the loop, and the
  // devices' destructors remove their links.
  bool stopping = false;
  boost::asio::signal_set signals(io, SIGINT, SIGTERM);
  signals.async_wait([&](boost::system::error_code ec, int) {
    if (ec) return;
    stopping = true;
    io.stop();
  });
  auto created = sw::SurveyRun::create(io, o.run);
  if (!created) throw CommandError(created.error());
  sw::SurveyRun& run = **created;

  if (!o.config_out.empty()) {
    const auto spans = sw::mounting_spans(run.survey());
    for (std::size_t i = 0; i < spans.size(); ++i) {
      const fs::path p = span_config_path(o.config_out, i);
      write_json_file(p, sw::daemon_config(o.run, run.world(), spans[i].mounting));
      std::printf("cavemapd config for survey time %.1f-%.1f s: %s\n", spans[i].start_s,
                  spans[i].end_s, p.c_str());
    }
  }

  const double duration = run.survey().duration_s();
  std::printf("cavemap sim: %s, survey \"%s\" (%.1f min of survey, %.1f s at %gx), seed %llu\n",
              std::string(run.world().name()).c_str(), o.run.survey.c_str(), duration / 60.0,
              duration / o.run.speed, o.run.speed, static_cast<unsigned long long>(o.run.seed));
  for (const char* role : {"sonar", "rov", "tether", "gps"}) {
    std::printf("  %-6s %s\n", role, run.device_path(role).c_str());
  }
  std::fflush(stdout);

  run.start();
  if (!o.truth.empty()) write_json_file(o.truth, run.truth_json());

  const bool tty = ::isatty(STDOUT_FILENO) != 0;

  boost::asio::steady_timer tick(io);
  std::string last_phase;
  std::chrono::steady_clock::time_point ended{};
  std::function<void()> on_tick = [&] {
    const sw::SurveyState s = run.state();
    const std::string phase =
        fmt::format("{}{}", sw::to_string(s.phase),
                    s.station >= 0 ? fmt::format(" station {}", s.station + 1) : std::string());
    if (tty) {
      std::printf("\r  %6.1f / %.1f s  %-24s", s.t_s, duration, phase.c_str());
      std::fflush(stdout);
    } else if (phase != last_phase) {
      std::printf("  t=%7.1f s  %s\n", s.t_s, phase.c_str());
      std::fflush(stdout);
    }
    last_phase = phase;
    if (run.finished()) {
      const auto now = std::chrono::steady_clock::now();
      if (ended == std::chrono::steady_clock::time_point{}) ended = now;
      if (now - ended >= std::chrono::duration<double>(o.linger_s)) {
        io.stop();
        return;
      }
    }
    tick.expires_after(200ms);
    tick.async_wait([&](boost::system::error_code ec) {
      if (!ec) on_tick();
    });
  };
  on_tick();
  io.run();
  run.stop();

  const sw::SurveyRunStats st = run.stats();
  std::printf(
      "%ssurvey %s at %.1f s: %llu pings, %llu ROV replies, %llu tether sentences, "
      "%llu GPS epochs, %llu GPS dropouts\n",
      tty ? "\n" : "", stopping ? "stopped" : "finished", run.survey_time_s(),
      static_cast<unsigned long long>(st.pings), static_cast<unsigned long long>(st.rov_replies),
      static_cast<unsigned long long>(st.tether_sentences),
      static_cast<unsigned long long>(st.gps_epochs),
      static_cast<unsigned long long>(st.gps_dropouts));
  // Whether the simulated head kept its own time (SeanetHeadStats): a head that renders its
  // pings too slowly for the speed sends fewer than the survey commanded.
  const nlohmann::json sonar = sw::stats_json(st)["sonar"];
  std::printf(
      "sonar: %lld pings commanded, %llu sent, %llu late (%.1f s behind), %lld lost (%.1f %%); "
      "render %.2f ms a ping on average, %.1f ms at most\n",
      sonar["pings_commanded"].get<long long>(), static_cast<unsigned long long>(st.pings),
      static_cast<unsigned long long>(st.pings_late), st.late_s,
      sonar["pings_lost"].get<long long>(), 100.0 * sonar["lost_fraction"].get<double>(),
      st.render_mean_ms, st.render_max_ms);
  if (!o.stats.empty()) write_json_file(o.stats, sw::stats_json(st));
  return 0;
}

}  // namespace

void add_sim(CLI::App& app, Action& action) {
  auto* cmd = app.add_subcommand(
      "sim", "run the simulated sonar, ROV, tether and GPS on pseudo-terminals, one survey");
  auto o = std::make_shared<SimOptions>();
  cmd->add_option("--world", o->run.world, "pool or cave")
      ->check(CLI::IsMember({"pool", "cave"}))
      ->capture_default_str();
  cmd->add_option("--survey", o->run.survey,
                  "full, short, or one set (pool: horizontal, vertical; cave: landed, hover, "
                  "vertical)")
      ->capture_default_str();
  cmd->add_option("--pty-dir", o->run.pty_dir, "folder for the sonar, rov, tether, gps links")
      ->required();
  cmd->add_option("--speed", o->run.speed, "survey seconds per real second")
      ->check(CLI::Range(0.01, 1000.0))
      ->capture_default_str();
  cmd->add_option("--seed", o->run.seed, "world detail, motion and device noise")
      ->capture_default_str();
  cmd->add_option("--noise", o->run.echo_noise, "sonar echo noise level (0 clean, 1 default)")
      ->check(CLI::Range(0.0, 10.0))
      ->capture_default_str();
  cmd->add_option("--position-noise", o->run.position_noise,
                  "scales the GPS's and tether's errors (0 exact, 1 default)")
      ->check(CLI::Range(0.0, 10.0))
      ->capture_default_str();
  cmd->add_option("--config-sigma-scale", o->run.config_sigma_scale,
                  "the --config-out file's GPS and tether sigma are the simulated errors times "
                  "this (1 default; 0.5 or 2 make a mis-set configuration)")
      ->check(CLI::Range(0.01, 100.0))
      ->capture_default_str();
  cmd->add_option("--tether", o->tether, "relative ($PKCFR offsets) or absolute (KCF's GGA)")
      ->capture_default_str();
  cmd->add_option("--truth", o->truth, "write the ground truth (JSON) here");
  cmd->add_option("--config-out", o->config_out,
                  "write a cavemapd config for the ptys (one per sonar mounting: FILE, FILE-2...)");
  cmd->add_option("--stats", o->stats,
                  "write the devices' figures (JSON) here at the end: pings commanded, sent, "
                  "late and lost");
  cmd->add_option("--linger", o->linger_s, "seconds to keep the devices up after the survey")
      ->check(CLI::Range(0.0, 3600.0))
      ->capture_default_str();
  cmd->callback([&action, o] { action = [o] { return run_sim(*o); }; });
}

}  // namespace cavemap::tools
