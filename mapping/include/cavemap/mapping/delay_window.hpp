#pragma once
// The delays of the last `capacity` items through a stage of the ray path (a ping waiting for
// its pose, a ray waiting to be published), for that stage's figures: median, 99th percentile
// and maximum. Bounded memory whatever the rate; figures() sorts a copy, so call it at a
// status display's pace, not per item. Not thread-safe: its owner's thread or lock.

#include <cstddef>
#include <cstdint>
#include <vector>

#include <nlohmann/json_fwd.hpp>

namespace cavemap::mapping {

struct DelayFigures {
  std::uint64_t count = 0;  // every delay ever added, not only the window's
  std::size_t window = 0;   // how many the percentiles are over
  double p50_ms = 0.0;
  double p99_ms = 0.0;
  double max_ms = 0.0;
};

class DelayWindow {
 public:
  static constexpr std::size_t kDefaultCapacity = 2000;
  explicit DelayWindow(std::size_t capacity = kDefaultCapacity);

  void add(double ms);
  [[nodiscard]] DelayFigures figures() const;

 private:
  std::vector<double> ring_;
  std::size_t capacity_;
  std::size_t next_ = 0;
  std::uint64_t count_ = 0;
};

// {"count", "window", "p50_ms", "p99_ms", "max_ms"}: the form STATUS shows.
[[nodiscard]] nlohmann::json to_json(const DelayFigures& f);

}  // namespace cavemap::mapping
