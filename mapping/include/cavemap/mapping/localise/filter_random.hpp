#pragma once
// The particle filter's random numbers: a small generator whose every draw is defined here, so a
// run is the same for a given seed on every platform and standard library (the distributions of
// <random> are implementation-defined). SplitMix64 (Steele, Lea and Flood 2014) for the bits,
// Box–Muller for normal variates.

#include <cmath>
#include <cstdint>
#include <numbers>

namespace cavemap::mapping::localise {

class FilterRandom {
 public:
  explicit FilterRandom(std::uint64_t seed) : state_(seed) {}

  std::uint64_t next() {
    std::uint64_t z = (state_ += 0x9E3779B97F4A7C15ULL);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
    return z ^ (z >> 31);
  }
  // Uniform in [0, 1): the top 53 bits.
  double uniform() { return static_cast<double>(next() >> 11) * 0x1.0p-53; }
  // Standard normal.
  double normal() {
    if (have_spare_) {
      have_spare_ = false;
      return spare_;
    }
    // 1 − u is in (0, 1]: the logarithm is finite.
    const double r = std::sqrt(-2.0 * std::log(1.0 - uniform()));
    const double phi = 2.0 * std::numbers::pi * uniform();
    spare_ = r * std::sin(phi);
    have_spare_ = true;
    return r * std::cos(phi);
  }

 private:
  std::uint64_t state_;
  double spare_ = 0.0;
  bool have_spare_ = false;
};

}  // namespace cavemap::mapping::localise
