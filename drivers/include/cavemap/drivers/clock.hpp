#pragma once
// The receive clock: both timestamps of an RxTime, read together in the read handler.

#include <ctime>

#include "cavemap/protocol/common/rx_time.hpp"

namespace cavemap::drivers {

[[nodiscard]] inline protocol::RxTime now() {
  timespec mono{};
  timespec real{};
  ::clock_gettime(CLOCK_MONOTONIC, &mono);
  ::clock_gettime(CLOCK_REALTIME, &real);
  return {mono.tv_sec * 1'000'000'000LL + mono.tv_nsec,
          real.tv_sec * 1'000'000'000LL + real.tv_nsec};
}

}  // namespace cavemap::drivers
