// Config parsing must turn any input into a config or a one-line error, never a crash.
#include <cstdint>
#include <string_view>

#include "cavemap/daemon/config.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  auto c = cavemap::daemon::parse_config(text);
  if (!c && c.error().empty()) __builtin_trap();  // every error says what was wrong
  return 0;
}
