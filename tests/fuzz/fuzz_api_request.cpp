// The API request parser must answer any line with a request or an error message, and the
// slice request's own parser (the one cavemapd runs) must give arguments that hold its promises.
#include <cmath>
#include <cstdint>
#include <string_view>

#include "cavemap/protocol/api/base64.hpp"
#include "cavemap/protocol/api/request.hpp"
#include "cavemap/protocol/api/slice_request.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view line(reinterpret_cast<const char*>(data), size);
  for (std::string_view token : {std::string_view{}, std::string_view{"secret"}}) {
    auto r = cavemap::protocol::api::parse_request(line, token);
    if (r) {
      (void)cavemap::protocol::api::number_arg(r->body, "z", 0, -1e6, 1e6);
      (void)cavemap::protocol::api::string_arg(r->body, "axis", "z");
      (void)cavemap::protocol::api::bool_arg(r->body, "enable", true);
      // Map requests: the slice arguments as cavemapd parses them, and base64 as a mirror
      // decodes it.
      namespace api = cavemap::protocol::api;
      if (const auto s = api::parse_slice_request(r->body)) {
        if (s->factor < 1 || s->factor > api::kMaxSliceFactor) __builtin_trap();
        if (!std::isfinite(s->position_m) || std::abs(s->position_m) > api::kMaxSlicePositionM) {
          __builtin_trap();
        }
        if (s->bounds) {
          const auto& b = *s->bounds;
          for (double v : b) {
            if (!std::isfinite(v)) __builtin_trap();
          }
          if (!(b[0] < b[2] && b[1] < b[3])) __builtin_trap();
        }
      } else if (s.error().empty()) {
        __builtin_trap();
      }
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
