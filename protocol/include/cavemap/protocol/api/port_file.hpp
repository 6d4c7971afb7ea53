#pragma once
// The file in which cavemapd says which TCP port its API listens on (docs/api.md, "Which
// port"): <state_dir>/api.port, the number and a newline, written (atomically) each time the
// socket starts listening and removed when the daemon stops. With `api.port` 0 the kernel
// chooses a free port, and this file is how a client (the tests, `cavemap demo`) learns it:
// no port is ever guessed free and then raced for.

#include <charconv>
#include <string>
#include <string_view>
#include <system_error>

#include <tl/expected.hpp>

namespace cavemap::protocol::api {

inline constexpr std::string_view kPortFileName = "api.port";

[[nodiscard]] inline std::string format_port_file(unsigned port) {
  return std::to_string(port) + "\n";
}

// "4730\n" -> 4730. Errors name what is wrong: empty (not written yet), not a number, out of
// range (1..65535), anything after the number but one newline.
[[nodiscard]] inline tl::expected<unsigned, std::string> parse_port_file(std::string_view text) {
  if (text.empty()) return tl::unexpected(std::string("api.port is empty"));
  if (text.back() == '\n') text.remove_suffix(1);
  unsigned port = 0;
  const auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), port);
  if (ec != std::errc() || end != text.data() + text.size()) {
    return tl::unexpected("api.port: \"" + std::string(text.substr(0, 16)) + "\" is not a port");
  }
  if (port == 0 || port > 65535) {
    return tl::unexpected("api.port: " + std::to_string(port) + " is not in 1..65535");
  }
  return port;
}

}  // namespace cavemap::protocol::api
