#pragma once
// The 8-bit cell value and its update rule.
//
// A cell stores log-odds in fixed point: L = (v − 128) · step, so v = 128 is p = 0.5 exactly
// (unknown, and also what every unallocated cell reads as). The thesis's update (§2.2,
// docs/method.md)
//     odds(p') = odds(p) · odds(p_s)
// is an addition in log-odds space, L' = L + logit(p_s), so a measurement becomes a signed integer
// delta round(logit(p_s) / step), computed once per intensity level (a 256-entry table in the
// beam model), and the per-cell work is an integer add and a clamp: no floating point, and no
// rounding that accumulates, since the sum of integer deltas is exact.
//
// The step is 1/32 nat by default: OctoMap's default clamps (0.1192 / 0.971, logit −2.0 / +3.51)
// fit inside ±127 steps, and the weakest evidence worth keeping (p_s ≈ 0.52) is still ±3 steps.
// The clamps keep a cell able to change its mind (OctoMap's clamping policy).

#include <algorithm>
#include <cmath>
#include <cstdint>

namespace cavemap::mapping {

inline constexpr std::uint8_t kUnknownCell = 128;
inline constexpr double kDefaultLogOddsStep = 1.0 / 32.0;

[[nodiscard]] inline double logit(double p) {
  return std::log(p / (1.0 - p));
}

// Applies a delta with the map's clamps. Clamping never moves a value against the evidence: a
// cell already beyond a clamp (set directly, e.g. by wall filling) is not pulled back by an update
// that agrees with it.
//
// Branch-free: the sign of the delta flips along every ray (free space, then the wall), and a
// branch on it was the octree's most mispredicted instruction. With t = v + delta, clamping t to
// [min(v, lo), max(v, hi)] is exactly "min(t, max(v, hi)) for delta > 0, max(t, min(v, lo))
// otherwise", since t lies on the side of v the delta points to.
[[nodiscard]] constexpr std::uint8_t apply_delta(std::uint8_t v, int delta, std::uint8_t clamp_lo,
                                                 std::uint8_t clamp_hi) {
  // As min and max (lo <= v <= hi, so this is the clamp of t to [lo, hi]): g++ 12 made the
  // nested conditional a compare and a branch, the min/max pair is two conditional moves.
  const int t = v + delta;
  const int lo = std::min<int>(v, clamp_lo);
  const int hi = std::max<int>(v, clamp_hi);
  return static_cast<std::uint8_t>(std::min(std::max(t, lo), hi));
}

// The scale of a map's cells: the log-odds step and the clamps, in cell units. Stored in the map
// file so that any reader turns cells back into probabilities.
struct LogOddsScale {
  double step = kDefaultLogOddsStep;
  std::uint8_t clamp_lo = 64;   // p = 0.119 at the default step (OctoMap: 0.1192)
  std::uint8_t clamp_hi = 240;  // p = 0.971 (OctoMap: 0.971)

  // The scale with clamps at the given probabilities (0 < lo < 0.5 < hi < 1), rounded inward so the
  // clamps never exceed what was asked.
  [[nodiscard]] static LogOddsScale with_clamps(double p_lo, double p_hi,
                                                double step = kDefaultLogOddsStep) {
    LogOddsScale s;
    s.step = step;
    s.clamp_lo =
        static_cast<std::uint8_t>(std::clamp(128.0 + std::ceil(logit(p_lo) / step), 0.0, 128.0));
    s.clamp_hi =
        static_cast<std::uint8_t>(std::clamp(128.0 + std::floor(logit(p_hi) / step), 128.0, 255.0));
    return s;
  }

  [[nodiscard]] double log_odds(std::uint8_t v) const { return (static_cast<int>(v) - 128) * step; }
  [[nodiscard]] double probability(std::uint8_t v) const {
    return 1.0 / (1.0 + std::exp(-log_odds(v)));
  }
  // The cell value nearest to probability p (0 < p < 1), within 0..255.
  [[nodiscard]] std::uint8_t value_for(double p) const {
    return static_cast<std::uint8_t>(std::clamp(128.0 + std::round(logit(p) / step), 0.0, 255.0));
  }
  // The delta a measurement p_s adds, rounded to the nearest step and limited to ±127. p_s = 0.5
  // gives 0, which changes nothing (and allocates nothing).
  [[nodiscard]] int delta_for(double p_s) const {
    return static_cast<int>(std::clamp(std::round(logit(p_s) / step), -127.0, 127.0));
  }
  [[nodiscard]] std::uint8_t apply(std::uint8_t v, int delta) const {
    return apply_delta(v, delta, clamp_lo, clamp_hi);
  }

  friend bool operator==(const LogOddsScale&, const LogOddsScale&) = default;
};

}  // namespace cavemap::mapping
