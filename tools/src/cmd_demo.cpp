// cavemap demo: the main job with no hardware.
//
// For now (until the simulated devices land) this starts a real cavemapd on the sample
// configuration, with no devices attached (they show as absent), shows its status through the
// API, and stops it. It says so plainly when it runs.

#include <netinet/in.h>
#include <signal.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <memory>
#include <thread>

#include <fmt/format.h>

#include "api_client.hpp"
#include "cavemap/sim/child_process.hpp"
#include "subcommands.hpp"

#ifndef CAVEMAP_SAMPLE_CONFIG_INSTALLED
#define CAVEMAP_SAMPLE_CONFIG_INSTALLED ""
#endif
#ifndef CAVEMAP_SAMPLE_CONFIG_SOURCE
#define CAVEMAP_SAMPLE_CONFIG_SOURCE ""
#endif

namespace cavemap::tools {
namespace {

namespace fs = std::filesystem;

struct DemoOptions {
  std::string out = "cavemap-demo";
};

fs::path find_daemon() {
  const fs::path beside = sim::executable_dir() / "cavemapd";
  if (fs::exists(beside)) return beside;
  for (const char* dir : {"/usr/sbin", "/usr/local/sbin", "/usr/bin", "/usr/local/bin"}) {
    if (fs::exists(fs::path(dir) / "cavemapd")) return fs::path(dir) / "cavemapd";
  }
  throw CommandError("cannot find cavemapd (looked beside cavemap and in the sbin directories)");
}

fs::path find_sample_config() {
  for (const char* p : {CAVEMAP_SAMPLE_CONFIG_SOURCE, CAVEMAP_SAMPLE_CONFIG_INSTALLED}) {
    if (*p != '\0' && fs::exists(p)) return p;
  }
  throw CommandError("cannot find cavemapd.sample.json");
}

// A port the kernel just gave out and took back: free now, for a daemon we start next.
unsigned free_port() {
  const int s = ::socket(AF_INET, SOCK_STREAM, 0);
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  socklen_t len = sizeof a;
  unsigned port = 0;
  if (::bind(s, reinterpret_cast<sockaddr*>(&a), sizeof a) == 0 &&
      ::getsockname(s, reinterpret_cast<sockaddr*>(&a), &len) == 0) {
    port = ntohs(a.sin_port);
  }
  ::close(s);
  if (port == 0) throw CommandError("cannot find a free TCP port on 127.0.0.1");
  return port;
}

int run_demo(const DemoOptions& o) {
  std::printf(
      "cavemap demo: NOTE: the simulated devices have not landed yet. This demo only starts\n"
      "cavemapd on its sample configuration (no devices are attached, so they show as absent),\n"
      "shows its status through the API, and stops it.\n\n");
  const fs::path out = fs::absolute(o.out);
  fs::create_directories(out / "state");
  const fs::path daemon = find_daemon();
  const fs::path config = find_sample_config();
  const unsigned port = free_port();
  const fs::path daemon_log = out / "cavemapd.log";
  fs::remove(daemon_log);
  std::printf("starting %s --config %s (API on 127.0.0.1:%u, log in %s)\n", daemon.c_str(),
              config.c_str(), port, daemon_log.c_str());
  auto child =
      sim::ChildProcess::spawn({daemon.string(), "--config", config.string(), "--state-dir",
                                (out / "state").string(), "--api-port", std::to_string(port)},
                               {}, daemon_log);
  if (!child) throw CommandError(child.error());

  ApiEndpoint endpoint{"127.0.0.1", port, ""};
  std::unique_ptr<ApiClient> client;
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(10);
  while (!client) {
    if (auto rc = child->wait_for(std::chrono::milliseconds(0))) {
      throw CommandError(
          fmt::format("cavemapd exited with code {} (see {})", *rc, daemon_log.string()));
    }
    try {
      client = std::make_unique<ApiClient>(endpoint);
    } catch (const CommandError&) {
      if (std::chrono::steady_clock::now() > deadline) throw;
      std::this_thread::sleep_for(std::chrono::milliseconds(100));
    }
  }
  const nlohmann::json status = client->request({{"cmd", "status"}}, "STATUS");
  std::printf("\ncavemapd is up (protocol %d.%d). Devices:\n",
              client->greeting().value("proto_major", 0),
              client->greeting().value("proto_minor", 0));
  for (const auto& d : status["devices"]) {
    std::printf("  %-7s %-6s %-10s %s\n", d.value("name", "?").c_str(),
                d.value("driver", "?").c_str(), d.value("state", "?").c_str(),
                d.value("message", "").c_str());
  }
  client.reset();
  child->signal(SIGTERM);
  const auto rc = child->wait_for(std::chrono::seconds(5));
  if (!rc) throw CommandError("cavemapd did not stop within 5 s of SIGTERM");
  std::printf("\ncavemapd stopped (exit code %d). Output is in %s\n", *rc, out.c_str());
  return *rc;
}

}  // namespace

void add_demo(CLI::App& app, Action& action) {
  auto* cmd = app.add_subcommand("demo", "the main job with no hardware");
  auto o = std::make_shared<DemoOptions>();
  cmd->add_option("--out", o->out, "output folder")->capture_default_str();
  cmd->callback([&action, o] { action = [o] { return run_demo(*o); }; });
}

}  // namespace cavemap::tools
