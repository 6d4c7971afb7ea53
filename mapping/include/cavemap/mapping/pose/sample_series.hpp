#pragma once
// A time-ordered series of measurements of one quantity (boat position, depth, a heading...),
// and the one rule by which the pose estimator reads any of them at an arbitrary time:
//
//   - between two samples that are each within `hold_max` of t: interpolate (the caller's lerp:
//     linear, or along the shorter arc for headings); sigma is the interpolated sample sigma plus
//     `sigma_rate` times the time to the nearer sample;
//   - otherwise, the nearest sample within `hold_max` of t, held: sigma grows by `sigma_rate`
//     times its age (GPS lost: the last boat position, an ever less certain one);
//   - otherwise: unknown. Nothing is ever extrapolated along a velocity.
//
// Times are nanoseconds on one clock (the receive time's steady clock, docs/pose.md). Samples
// must arrive in increasing time order; check() says why one does not fit.

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <deque>
#include <optional>

namespace cavemap::mapping::pose {

template <class T>
struct Sample {
  std::int64_t t_ns = 0;
  T value{};
  double sigma = 0.0;  // 1-sigma uncertainty of this sample, in the quantity's unit
};

struct ReadLimits {
  std::int64_t hold_max_ns = 0;  // the extrapolation limit: no sample this near = unknown
  double sigma_rate = 0.0;       // sigma growth per second away from a sample
};

template <class T>
struct Reading {
  T value{};
  double sigma = 0.0;
  double age_s = 0.0;         // time from t to the nearest sample used
  bool interpolated = false;  // between two samples (false: one sample, held or exact)
};

enum class SeriesOrder {
  ok,
  out_of_order,  // earlier than the latest sample
  duplicate,     // the same time as the latest sample
};

template <class T>
class SampleSeries {
 public:
  // `max_samples` bounds memory whatever a source does; the oldest go first.
  explicit SampleSeries(std::size_t max_samples = kDefaultMaxSamples) : max_samples_(max_samples) {}

  [[nodiscard]] SeriesOrder check(std::int64_t t_ns) const {
    if (samples_.empty() || t_ns > samples_.back().t_ns) return SeriesOrder::ok;
    return t_ns == samples_.back().t_ns ? SeriesOrder::duplicate : SeriesOrder::out_of_order;
  }

  // Precondition: check(sample.t_ns) == SeriesOrder::ok.
  void push(const Sample<T>& sample) {
    samples_.push_back(sample);
    if (samples_.size() > max_samples_) samples_.pop_front();
  }

  [[nodiscard]] bool empty() const { return samples_.empty(); }
  [[nodiscard]] std::size_t size() const { return samples_.size(); }
  [[nodiscard]] const Sample<T>* latest() const {
    return samples_.empty() ? nullptr : &samples_.back();
  }

  // Drops samples older than `t_ns`, except the last one before it (it still brackets t_ns).
  void prune_before(std::int64_t t_ns) {
    while (samples_.size() > 1 && samples_[1].t_ns <= t_ns) samples_.pop_front();
  }

  // The series read at t_ns by the rule above. `lerp(a, b, f)` blends two values, f in [0, 1].
  template <class Lerp>
  [[nodiscard]] std::optional<Reading<T>> at(std::int64_t t_ns, ReadLimits limits,
                                             Lerp&& lerp) const {
    if (samples_.empty()) return std::nullopt;
    const auto after =
        std::upper_bound(samples_.begin(), samples_.end(), t_ns,
                         [](std::int64_t t, const Sample<T>& s) { return t < s.t_ns; });
    const Sample<T>* before = after == samples_.begin() ? nullptr : &*std::prev(after);
    const Sample<T>* next = after == samples_.end() ? nullptr : &*after;
    if (before != nullptr && before->t_ns == t_ns) {
      return Reading<T>{before->value, before->sigma, 0.0, false};
    }
    const std::int64_t to_before = before != nullptr ? t_ns - before->t_ns : 0;
    const std::int64_t to_next = next != nullptr ? next->t_ns - t_ns : 0;
    const bool before_ok = before != nullptr && to_before <= limits.hold_max_ns;
    const bool next_ok = next != nullptr && to_next <= limits.hold_max_ns;
    if (before_ok && next_ok) {
      const double f =
          static_cast<double>(to_before) / static_cast<double>(next->t_ns - before->t_ns);
      const double age_s = static_cast<double>(std::min(to_before, to_next)) * 1e-9;
      return Reading<T>{
          lerp(before->value, next->value, f),
          before->sigma + f * (next->sigma - before->sigma) + limits.sigma_rate * age_s, age_s,
          true};
    }
    // At most one neighbour is near enough: hold it.
    if (!before_ok && !next_ok) return std::nullopt;
    const Sample<T>& held = before_ok ? *before : *next;
    const double age_s = static_cast<double>(before_ok ? to_before : to_next) * 1e-9;
    return Reading<T>{held.value, held.sigma + limits.sigma_rate * age_s, age_s, false};
  }

  static constexpr std::size_t kDefaultMaxSamples = 100'000;

 private:
  std::deque<Sample<T>> samples_;
  std::size_t max_samples_;
};

}  // namespace cavemap::mapping::pose
