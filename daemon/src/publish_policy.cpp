#include "cavemap/daemon/publish_policy.hpp"

#include <time.h>

#include <algorithm>

namespace cavemap::daemon {
namespace {

// A ping older than this when its ray is published has a receive time from another clock (a
// replayed or synthetic ray): not a delay of this daemon's.
constexpr std::int64_t kMaxDelayNs = 600'000'000'000;
// Rays integrated between two publications whose delays are kept (a full queue's worth at
// most is integrated in one go; this bounds memory whatever a caller does).
constexpr std::size_t kMaxUnpublished = 1 << 16;

}  // namespace

PublishPolicy::PublishPolicy(clock::duration min_interval)
    : min_interval_(std::max(min_interval, clock::duration::zero())), interval_(min_interval_) {}

void PublishPolicy::integrated(std::int64_t ping_utc_ns) {
  changed_ = true;
  if (unpublished_ping_ns_.size() < kMaxUnpublished) unpublished_ping_ns_.push_back(ping_utc_ns);
}

void PublishPolicy::published(clock::time_point start, clock::duration cpu) {
  changed_ = false;
  interval_ = std::max(min_interval_, cpu * kCostRatio);
  next_allowed_ = start + interval_;
}

PublishPolicy::clock::duration PublishPolicy::thread_cpu_time() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return std::chrono::seconds(ts.tv_sec) + std::chrono::nanoseconds(ts.tv_nsec);
}

void PublishPolicy::count_delays(std::chrono::system_clock::time_point published_utc,
                                 mapping::DelayWindow& into) {
  const std::int64_t now_ns =
      std::chrono::duration_cast<std::chrono::nanoseconds>(published_utc.time_since_epoch())
          .count();
  for (std::int64_t t : unpublished_ping_ns_) {
    const std::int64_t d = now_ns - t;
    if (d >= 0 && d <= kMaxDelayNs) into.add(static_cast<double>(d) * 1e-6);
  }
  unpublished_ping_ns_.clear();
}

}  // namespace cavemap::daemon
