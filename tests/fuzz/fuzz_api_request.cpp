// The API request parser must answer any line with a request or an error message.
#include <cstdint>
#include <string_view>

#include "cavemap/protocol/api/base64.hpp"
#include "cavemap/protocol/api/request.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view line(reinterpret_cast<const char*>(data), size);
  for (std::string_view token : {std::string_view{}, std::string_view{"secret"}}) {
    auto r = cavemap::protocol::api::parse_request(line, token);
    if (r) {
      (void)cavemap::protocol::api::number_arg(r->body, "z", 0, -1e6, 1e6);
      (void)cavemap::protocol::api::string_arg(r->body, "axis", "z");
      (void)cavemap::protocol::api::bool_arg(r->body, "enable", true);
      // Map requests: slice arguments, and base64 as a mirror decodes it.
      (void)cavemap::protocol::api::number_arg(r->body, "position", 0, -1e12, 1e12);
      (void)cavemap::protocol::api::string_arg(r->body, "reduce", "max");
      if (auto cells = cavemap::protocol::api::string_arg(r->body, "cells", ""); cells) {
        if (auto bytes = cavemap::protocol::api::base64_decode(*cells);
            bytes && cavemap::protocol::api::base64_encode(*bytes) != *cells) {
          __builtin_trap();  // decoding accepted what encoding would not give back
        }
      }
    } else if (r.error().empty()) {
      __builtin_trap();
    }
  }
  return 0;
}
