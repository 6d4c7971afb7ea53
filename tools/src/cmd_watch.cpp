// cavemap watch: stream live events from a running daemon (device state, pings, telemetry,
// positions, pose, map changes), one line each, until interrupted or --count/--seconds.

#include <cstdio>
#include <ctime>
#include <memory>

#include <fmt/format.h>

#include "api_client.hpp"
#include "subcommands.hpp"

namespace cavemap::tools {
namespace {

struct WatchOptions {
  ApiEndpoint endpoint;
  std::vector<std::string> streams;  // empty: every stream the daemon offers
  std::vector<std::string> rates;    // "ping=10"
  bool json = false;
  long count = 0;      // 0 = no limit
  double seconds = 0;  // 0 = no limit
};

std::string clock_time(const nlohmann::json& e) {
  if (!e.contains("time") || !e["time"].is_number()) return "--:--:--.---";
  const double t = e["time"].get<double>();
  const auto secs = static_cast<std::time_t>(t);
  std::tm tm{};
  ::gmtime_r(&secs, &tm);
  return fmt::format("{:02}:{:02}:{:02}.{:03}", tm.tm_hour, tm.tm_min, tm.tm_sec,
                     static_cast<int>((t - static_cast<double>(secs)) * 1000));
}

// One readable line per event; fields that are absent are left out.
std::string describe(const nlohmann::json& e) {
  const std::string cls = e.value("class", "?");
  std::string s = fmt::format("{} {:<9} {:<7}", clock_time(e), cls, e.value("device", ""));
  auto num = [&](const char* key, const char* fmtstr) {
    if (e.contains(key) && e[key].is_number())
      s += fmt::format(fmt::runtime(fmtstr), e[key].get<double>());
  };
  if (cls == "DEVICE") {
    s += fmt::format(" {} ({})", e.value("state", "?"), e.value("message", ""));
  } else if (cls == "HEAD_DATA") {
    num("bearing_deg", " bearing {:.1f}°");
    if (e.contains("intensities")) {
      int peak = 0;
      for (const auto& v : e["intensities"]) peak = std::max(peak, v.get<int>());
      s += fmt::format(" {} bins peak {}", e["intensities"].size(), peak);
    }
    num("bin_length_m", " bin {:.4f} m");
  } else if (cls == "TELEMETRY") {
    num("depth_m", " depth {:.2f} m");
    num("heading_deg", " heading {:.1f}° mag");
    num("true_heading_deg", " {:.1f}° true");
  } else if (cls == "FIX") {
    num("lat", " {:.7f}");
    num("lon", " {:.7f}");
    num("quality", " q{:.0f}");
    num("hdop", " hdop {:.1f}");
  } else {
    nlohmann::json rest = e;
    for (const char* k : {"class", "device", "time"}) rest.erase(k);
    s += " " + rest.dump();
  }
  return s;
}

int run_watch(const WatchOptions& o) {
  ApiClient client(o.endpoint);
  nlohmann::json streams = nlohmann::json::object();
  for (const auto& name : o.streams) streams[name] = nullptr;
  if (o.streams.empty() && o.rates.empty()) streams = "all";
  for (const auto& r : o.rates) {
    const auto eq = r.find('=');
    if (eq == std::string::npos)
      throw CommandError(fmt::format("--rate {}: expected STREAM=HZ", r));
    try {
      streams[r.substr(0, eq)] = std::stod(r.substr(eq + 1));
    } catch (const std::exception&) {
      throw CommandError(fmt::format("--rate {}: {} is not a number", r, r.substr(eq + 1)));
    }
  }
  // Streams the daemon does not offer (yet) are an error from the daemon, naming them.
  const nlohmann::json reply = client.request({{"cmd", "watch"}, {"streams", streams}}, "WATCH");
  if (!o.json) std::fprintf(stderr, "watching %s\n", reply["streams"].dump().c_str());
  const auto deadline = std::chrono::steady_clock::now() +
                        std::chrono::milliseconds(static_cast<long>(o.seconds * 1000));
  long n = 0;
  // Short reads, so --seconds is honoured even when nothing happens.
  client.set_timeout(std::chrono::milliseconds(200));
  for (;;) {
    if (o.count > 0 && n >= o.count) break;
    if (o.seconds > 0 && std::chrono::steady_clock::now() >= deadline) break;
    nlohmann::json e;
    try {
      e = client.read_line();
    } catch (const CommandError& err) {
      // No event within the read timeout is not an error while watching.
      if (std::string_view(err.what()).find("did not answer") != std::string_view::npos) continue;
      throw;
    }
    ++n;
    const std::string line = o.json ? e.dump() : describe(e);
    std::printf("%s\n", line.c_str());
    std::fflush(stdout);
  }
  return 0;
}

}  // namespace

void add_watch(CLI::App& app, Action& action) {
  auto* cmd = app.add_subcommand("watch", "stream live events from a running cavemapd");
  auto o = std::make_shared<WatchOptions>();
  add_endpoint_options(*cmd, o->endpoint);
  cmd->add_option("--streams", o->streams,
                  "streams to watch, e.g. device,ping,telemetry,position,pose,map (default: all)")
      ->delimiter(',');
  cmd->add_option("--rate", o->rates, "STREAM=HZ: at most this many events per second")
      ->delimiter(',');
  cmd->add_flag("--json", o->json, "print each event as its JSON line");
  cmd->add_option("--count", o->count, "stop after this many events");
  cmd->add_option("--seconds", o->seconds, "stop after this many seconds");
  cmd->callback([&action, o] { action = [o] { return run_watch(*o); }; });
}

}  // namespace cavemap::tools
