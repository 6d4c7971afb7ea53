// The API request parser must answer any line with a request or an error message.
#include <cstdint>
#include <string_view>

#include "cavemap/protocol/api/request.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view line(reinterpret_cast<const char*>(data), size);
  for (std::string_view token : {std::string_view{}, std::string_view{"secret"}}) {
    auto r = cavemap::protocol::api::parse_request(line, token);
    if (r) {
      (void)cavemap::protocol::api::number_arg(r->body, "z", 0, -1e6, 1e6);
      (void)cavemap::protocol::api::string_arg(r->body, "axis", "z");
      (void)cavemap::protocol::api::bool_arg(r->body, "enable", true);
    } else if (r.error().empty()) {
      __builtin_trap();
    }
  }
  return 0;
}
