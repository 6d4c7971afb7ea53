#pragma once
// A child process (cavemapd under `cavemap demo`, or under an end-to-end test): started with
// posix_spawn, signalled, and waited for with a deadline so nothing can hang.

#include <sys/types.h>

#include <chrono>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include <tl/expected.hpp>

namespace cavemap::sim {

class ChildProcess {
 public:
  // argv[0] is the program path. Extra environment entries ("NAME=value") are added to ours.
  // stdout/stderr: empty keeps ours; otherwise both are appended to that file.
  static tl::expected<ChildProcess, std::string> spawn(
      const std::vector<std::string>& argv, const std::vector<std::string>& extra_env = {},
      const std::filesystem::path& output = {});

  ChildProcess(ChildProcess&& other) noexcept;
  ChildProcess& operator=(ChildProcess&& other) noexcept;
  ChildProcess(const ChildProcess&) = delete;
  ChildProcess& operator=(const ChildProcess&) = delete;
  // Kills (SIGKILL) and reaps a child that is still running.
  ~ChildProcess();

  [[nodiscard]] pid_t pid() const { return pid_; }
  bool signal(int signo);
  // The exit code (or 128 + signal) once it has exited; nullopt if still running at the deadline.
  std::optional<int> wait_for(std::chrono::milliseconds timeout);
  [[nodiscard]] bool running();

 private:
  explicit ChildProcess(pid_t pid) : pid_(pid) {}
  pid_t pid_ = -1;
  std::optional<int> status_;
};

// The directory of the running executable (/proc/self/exe), to find sibling binaries.
[[nodiscard]] std::filesystem::path executable_dir();

}  // namespace cavemap::sim
