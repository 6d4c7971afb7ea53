#pragma once
// The built cavemapd as a child process, for end-to-end tests: its own temporary directory
// (config, state directory, captured output), and the API on a port the kernel chose
// (`--api-port 0`; the daemon tells it in state_dir/api.port, docs/api.md).

#include <chrono>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "api_test_client.hpp"
#include "cavemap/sim/child_process.hpp"
#include "test_support.hpp"

namespace cavemap::test {

class DaemonProcess {
 public:
  DaemonProcess() = default;

  // Writes `config` to dir()/cavemapd.json and starts cavemapd on it with --state-dir
  // dir()/state and --api-port 0. Returns false (and the reason in error()) if it cannot.
  bool start(const nlohmann::json& config, const std::vector<std::string>& extra_args = {},
             const std::vector<std::string>& extra_env = {});
  // Starts on an existing config file.
  bool start_file(const std::filesystem::path& config,
                  const std::vector<std::string>& extra_args = {},
                  const std::vector<std::string>& extra_env = {});

  // Connects to the API and reads the greeting; nullopt after `timeout`.
  std::optional<ApiTestClient> connect(
      std::chrono::milliseconds timeout = std::chrono::seconds(10));
  // SIGTERM and wait; the exit code, or nullopt if it did not stop within `timeout`.
  std::optional<int> stop(std::chrono::milliseconds timeout = std::chrono::seconds(5));

  [[nodiscard]] const std::filesystem::path& dir() const { return dir_.path(); }
  [[nodiscard]] std::filesystem::path state_dir() const { return dir_.path() / "state"; }
  [[nodiscard]] std::filesystem::path log_file() const { return dir_.path() / "cavemapd.log"; }
  [[nodiscard]] std::string output() const { return read_file(log_file()); }
  // The port the running daemon's API listens on, waiting (up to 10 s) until it says; 0 (and
  // the reason in error()) if it does not.
  [[nodiscard]] unsigned port();
  [[nodiscard]] const std::string& error() const { return error_; }
  sim::ChildProcess& process() { return *child_; }

 private:
  TempDir dir_;
  unsigned port_ = 0;  // known once the daemon wrote it
  std::optional<sim::ChildProcess> child_;
  std::string error_;
};

}  // namespace cavemap::test
