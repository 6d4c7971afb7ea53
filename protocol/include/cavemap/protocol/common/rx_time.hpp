#pragma once
// Receive time of a chunk of bytes: both clocks, in nanoseconds, taken once in the read handler.
//
// The monotonic clock orders events and measures intervals (it never jumps); the UTC clock says
// when, for the log and for matching against GPS time. Both are kept because neither can be
// recovered from the other after the fact (NTP steps, suspend).

#include <cstdint>

namespace cavemap::protocol {

struct RxTime {
  std::int64_t steady_ns = 0;  // CLOCK_MONOTONIC
  std::int64_t utc_ns = 0;     // CLOCK_REALTIME, nanoseconds since the Unix epoch

  friend bool operator==(const RxTime&, const RxTime&) = default;
};

}  // namespace cavemap::protocol
