#include "cavemap/sim/daemon_port.hpp"

#include <fstream>
#include <sstream>
#include <system_error>
#include <thread>

#include <fmt/format.h>

#include "cavemap/protocol/api/port_file.hpp"

namespace cavemap::sim {

std::filesystem::path api_port_file(const std::filesystem::path& state_dir) {
  return state_dir / protocol::api::kPortFileName;
}

void forget_api_port(const std::filesystem::path& state_dir) {
  std::error_code ec;
  std::filesystem::remove(api_port_file(state_dir), ec);
}

tl::expected<unsigned, std::string> wait_for_api_port(ChildProcess& daemon,
                                                      const std::filesystem::path& state_dir,
                                                      std::chrono::milliseconds timeout) {
  const auto file = api_port_file(state_dir);
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  std::string last_error = "not written";
  while (true) {
    // The daemon writes the file by rename: it is absent or whole, never half written.
    std::ifstream in(file);
    if (in) {
      std::ostringstream text;
      text << in.rdbuf();
      auto port = protocol::api::parse_port_file(text.str());
      if (port) return *port;
      last_error = port.error();
    }
    if (const auto rc = daemon.wait_for(std::chrono::milliseconds(0))) {
      return tl::unexpected(
          fmt::format("cavemapd exited with code {} before it listened on its API port", *rc));
    }
    if (std::chrono::steady_clock::now() >= deadline) {
      return tl::unexpected(fmt::format("cavemapd did not write {} within {} ms ({})",
                                        file.string(), timeout.count(), last_error));
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
}

}  // namespace cavemap::sim
