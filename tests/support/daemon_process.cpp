#include "daemon_process.hpp"

#include <signal.h>

#include <fstream>

#include "cavemap/sim/daemon_port.hpp"

namespace cavemap::test {

bool DaemonProcess::start(const nlohmann::json& config, const std::vector<std::string>& extra_args,
                          const std::vector<std::string>& extra_env) {
  const auto file = dir() / "cavemapd.json";
  std::ofstream(file) << config.dump(2);
  return start_file(file, extra_args, extra_env);
}

bool DaemonProcess::start_file(const std::filesystem::path& config,
                               const std::vector<std::string>& extra_args,
                               const std::vector<std::string>& extra_env) {
  std::vector<std::string> argv = {
      (bin_dir() / "cavemapd").string(),
      "--config",
      config.string(),
      "--state-dir",
      state_dir().string(),
      "--api-port",
      "0",
      "--http-port",  // the viewer on any free port: tests run in parallel
      "0"};
  argv.insert(argv.end(), extra_args.begin(), extra_args.end());
  port_ = 0;
  sim::forget_api_port(state_dir());
  auto c = sim::ChildProcess::spawn(argv, extra_env, log_file());
  if (!c) {
    error_ = c.error();
    return false;
  }
  child_.emplace(std::move(*c));
  return true;
}

unsigned DaemonProcess::port() {
  if (port_ != 0 || !child_) return port_;
  auto p = sim::wait_for_api_port(*child_, state_dir(), std::chrono::seconds(10));
  if (p) {
    port_ = *p;
  } else {
    error_ = p.error();
  }
  return port_;
}

std::optional<ApiTestClient> DaemonProcess::connect(std::chrono::milliseconds timeout) {
  if (port() == 0) return std::nullopt;
  auto client = ApiTestClient::connect(port_, timeout);
  if (!client) return std::nullopt;
  auto greeting = client->read_json();
  if (!greeting || greeting->value("class", "") != "VERSION") return std::nullopt;
  return client;
}

std::optional<int> DaemonProcess::stop(std::chrono::milliseconds timeout) {
  if (!child_) return std::nullopt;
  child_->signal(SIGTERM);
  return child_->wait_for(timeout);
}

}  // namespace cavemap::test
