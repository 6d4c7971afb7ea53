#include "cavemap/mapping/delay_window.hpp"

#include <algorithm>
#include <cmath>

#include <nlohmann/json.hpp>

namespace cavemap::mapping {

DelayWindow::DelayWindow(std::size_t capacity) : capacity_(std::max<std::size_t>(capacity, 1)) {
  ring_.reserve(capacity_);
}

void DelayWindow::add(double ms) {
  if (!std::isfinite(ms)) return;
  ++count_;
  if (ring_.size() < capacity_) {
    ring_.push_back(ms);
    return;
  }
  ring_[next_] = ms;
  next_ = (next_ + 1) % capacity_;
}

DelayFigures DelayWindow::figures() const {
  DelayFigures f;
  f.count = count_;
  f.window = ring_.size();
  if (ring_.empty()) return f;
  std::vector<double> sorted = ring_;
  std::sort(sorted.begin(), sorted.end());
  // Nearest rank: the smallest delay at least p of the window does not exceed.
  const auto rank = [&](double p) {
    const auto n = static_cast<double>(sorted.size());
    const auto i = static_cast<std::size_t>(std::ceil(p * n));
    return sorted[std::clamp<std::size_t>(i, 1, sorted.size()) - 1];
  };
  f.p50_ms = rank(0.50);
  f.p99_ms = rank(0.99);
  f.max_ms = sorted.back();
  return f;
}

nlohmann::json to_json(const DelayFigures& f) {
  return {{"count", f.count},
          {"window", f.window},
          {"p50_ms", f.p50_ms},
          {"p99_ms", f.p99_ms},
          {"max_ms", f.max_ms}};
}

}  // namespace cavemap::mapping
