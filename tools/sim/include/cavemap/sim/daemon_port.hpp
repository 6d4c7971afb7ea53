#pragma once
// The API port of a cavemapd started on `--api-port 0`: the daemon writes the port the kernel
// gave it to <state_dir>/api.port once it listens (protocol/api/port_file.hpp). `cavemap demo`
// and the end-to-end tests start their daemons that way, so two of them never race for a port.

#include <chrono>
#include <filesystem>
#include <string>

#include <tl/expected.hpp>

#include "cavemap/sim/child_process.hpp"

namespace cavemap::sim {

// <state_dir>/api.port.
[[nodiscard]] std::filesystem::path api_port_file(const std::filesystem::path& state_dir);

// Removes a port file an earlier run left behind (a daemon killed, not stopped), so that the
// next wait reads the new daemon's port, not the old one's.
void forget_api_port(const std::filesystem::path& state_dir);

// Waits until `daemon` has written its port file, polling every 10 ms. Errors: the daemon
// exited first (its exit code), or `timeout` passed (with what the file held, if anything).
[[nodiscard]] tl::expected<unsigned, std::string> wait_for_api_port(
    ChildProcess& daemon, const std::filesystem::path& state_dir,
    std::chrono::milliseconds timeout);

}  // namespace cavemap::sim
