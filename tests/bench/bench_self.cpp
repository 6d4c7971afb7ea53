// The harness's own baseline: a known loop, so every report shows the machine's speed on
// something that never changes with cavemap's code.
#include <cstdint>

#include "bench.hpp"

CAVEMAP_BENCH(harness) {
  const std::uint64_t n = ctx.pick<std::uint64_t>(1'000'000, 50'000'000, 200'000'000);
  volatile std::uint64_t sink = 0;
  std::uint64_t x = 88172645463325252ULL;
  const double s = cavemap::bench::seconds([&] {
    for (std::uint64_t i = 0; i < n; ++i) {  // xorshift64: a dependent chain, no memory traffic
      x ^= x << 13;
      x ^= x >> 7;
      x ^= x << 17;
    }
    sink = x;
  });
  ctx.row("xorshift64 steps", static_cast<double>(n) / s / 1e6, "M/s", "reference loop");
}
