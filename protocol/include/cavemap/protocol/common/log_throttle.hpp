#pragma once
// Which occurrences of a repeated warning reach the log: the first few in full, then every
// thousandth with the count so far. A source that fails on every frame (a wrong baud, a stuck
// writer) must not flood the journal, and the count must still show how often it happened.

#include <cstdint>

namespace cavemap::log {

struct Throttle {
  std::uint64_t in_full = 10;  // the first occurrences, each logged
  std::uint64_t every = 1000;  // then only each this-many-th

  // Whether the n-th occurrence (counting from 1) is logged.
  [[nodiscard]] constexpr bool logs(std::uint64_t n) const {
    return n != 0 && (n <= in_full || n % every == 0);
  }
  // Whether a logged line should carry the count: past the ones logged in full, the line
  // stands for the ones skipped since the last.
  [[nodiscard]] constexpr bool counts(std::uint64_t n) const { return n > in_full; }
};

// The one policy every repeated warning uses.
inline constexpr Throttle kRepeatedWarning{};

}  // namespace cavemap::log
