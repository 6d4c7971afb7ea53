#pragma once
// When the map worker publishes a snapshot for readers (docs/map.md): as soon as the map has
// changed, at most once every `min_interval`, and never so often that publishing takes more
// than 1/kCostRatio of the writer's time. A publication is cheap (an O(1) copy and a walk of
// the tree's nodes), but that walk grows with the map: a map of a million bricks publishes
// less often rather than starving its own updates.
//
// It also remembers the pings of the rays integrated since the last publication, so that the
// delay from each ping's receive time to the publication that made it visible can be counted.

#include <chrono>
#include <cstdint>
#include <vector>

#include "cavemap/mapping/delay_window.hpp"

namespace cavemap::daemon {

class PublishPolicy {
 public:
  using clock = std::chrono::steady_clock;
  // Publishing may take at most this fraction's inverse of the writer's time.
  static constexpr int kCostRatio = 20;

  explicit PublishPolicy(clock::duration min_interval);

  // A ray integrated since the last publication; `ping_utc_ns` is its ping's receive time.
  void integrated(std::int64_t ping_utc_ns);
  [[nodiscard]] bool changed() const { return changed_; }
  void mark_changed() { changed_ = true; }
  // The moment the next publication may happen (only meaningful when changed()).
  [[nodiscard]] clock::time_point next_allowed() const { return next_allowed_; }
  [[nodiscard]] bool due(clock::time_point now) const { return changed_ && now >= next_allowed_; }
  // A publication began at `start` and cost the writer `cpu` of its thread's CPU time (not
  // wall time: a writer preempted by other processes must not publish less for it).
  void published(clock::time_point start, clock::duration cpu);
  // The calling thread's CPU time so far (CLOCK_THREAD_CPUTIME_ID).
  [[nodiscard]] static clock::duration thread_cpu_time();
  // Adds the delay of every ray integrated before the last publication, from its ping's
  // receive time to `published_utc`, to `into`; then forgets them.
  void count_delays(std::chrono::system_clock::time_point published_utc,
                    mapping::DelayWindow& into);

  // The gap the last publication's cost imposes before the next one.
  [[nodiscard]] clock::duration interval() const { return interval_; }

 private:
  clock::duration min_interval_;
  clock::duration interval_;
  clock::time_point next_allowed_{};
  bool changed_ = false;
  std::vector<std::int64_t> unpublished_ping_ns_;
};

}  // namespace cavemap::daemon
