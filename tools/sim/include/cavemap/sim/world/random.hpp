#pragma once
// Counter-based randomness for the simulated worlds: every value is a pure function of
// (seed, what it is for, index), so a world, a ping or a trajectory is the same for a seed no
// matter in which order, or how often, it is computed (a pseudo-random *stream* would make the
// 1000th ping depend on the 999 before it).

#include <cmath>
#include <cstdint>
#include <numbers>

namespace cavemap::sim::world {

// splitmix64's finaliser (Steele, Lea, Flood 2014): a bijective, well-mixed 64-bit hash.
[[nodiscard]] constexpr std::uint64_t mix64(std::uint64_t x) {
  x += 0x9E3779B97F4A7C15ULL;
  x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ULL;
  x = (x ^ (x >> 27)) * 0x94D049BB133111EBULL;
  return x ^ (x >> 31);
}

// Combines keys into one: hash(a, b) != hash(b, a).
[[nodiscard]] constexpr std::uint64_t hash_combine(std::uint64_t a, std::uint64_t b) {
  return mix64(a ^ (mix64(b) + 0x632BE59BD9B4E019ULL + (a << 6) + (a >> 2)));
}

// [0, 1), 53 random bits.
[[nodiscard]] constexpr double unit01(std::uint64_t h) {
  return static_cast<double>(h >> 11) * (1.0 / 9007199254740992.0);
}

// (0, 1]: safe under a logarithm.
[[nodiscard]] constexpr double unit01_open_low(std::uint64_t h) {
  return (static_cast<double>(h >> 11) + 1.0) * (1.0 / 9007199254740992.0);
}

// Exponential with mean 1: the power of fully developed speckle (a Rayleigh amplitude squared).
[[nodiscard]] inline double exponential1(std::uint64_t h) {
  return -std::log(unit01_open_low(h));
}

// Standard normal (Box-Muller on two derived uniforms).
[[nodiscard]] inline double normal01(std::uint64_t h) {
  const double u1 = unit01_open_low(h);
  const double u2 = unit01(mix64(h ^ 0xD1B54A32D192ED03ULL));
  return std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * std::numbers::pi * u2);
}

// Names for the streams a seed feeds, so that two uses never share values by accident.
enum class Stream : std::uint64_t {
  rubble = 1,
  roughness = 2,
  ping = 3,
  subray = 4,
  drift = 5,
  gps = 6,
  tether = 7,
  hover = 8,
};

[[nodiscard]] constexpr std::uint64_t stream_key(std::uint64_t seed, Stream s) {
  return hash_combine(seed, static_cast<std::uint64_t>(s));
}

// Smooth 3-D value noise in [-1, 1] on a lattice of spacing 1 (quintic fade, so it is C2),
// deterministic for a key. Its derivative along any axis is at most kMaxSlope per unit, which
// is what a sphere tracer needs to stay safe on a displaced surface.
class ValueNoise {
 public:
  static constexpr double kMaxSlope = 2.0 * 15.0 / 8.0;  // 2 (value range) * max fade' (15/8)

  explicit constexpr ValueNoise(std::uint64_t key) : key_(key) {}

  [[nodiscard]] double operator()(double x, double y, double z) const {
    const double fx = std::floor(x), fy = std::floor(y), fz = std::floor(z);
    const auto ix = static_cast<std::int64_t>(fx), iy = static_cast<std::int64_t>(fy),
               iz = static_cast<std::int64_t>(fz);
    const double ux = fade(x - fx), uy = fade(y - fy), uz = fade(z - fz);
    double c[2][2][2];
    for (int dz = 0; dz < 2; ++dz)
      for (int dy = 0; dy < 2; ++dy)
        for (int dx = 0; dx < 2; ++dx) c[dz][dy][dx] = lattice(ix + dx, iy + dy, iz + dz);
    const auto lerp = [](double a, double b, double t) { return a + (b - a) * t; };
    const double x00 = lerp(c[0][0][0], c[0][0][1], ux), x10 = lerp(c[0][1][0], c[0][1][1], ux);
    const double x01 = lerp(c[1][0][0], c[1][0][1], ux), x11 = lerp(c[1][1][0], c[1][1][1], ux);
    return lerp(lerp(x00, x10, uy), lerp(x01, x11, uy), uz);
  }

 private:
  static constexpr double fade(double t) { return t * t * t * (t * (t * 6.0 - 15.0) + 10.0); }
  [[nodiscard]] double lattice(std::int64_t x, std::int64_t y, std::int64_t z) const {
    // One finaliser over the coordinates spread by large odd constants (the usual spatial
    // hash, Teschner et al. 2003): eight of these per sample, so it must be cheap.
    const std::uint64_t h = mix64(key_ ^ (static_cast<std::uint64_t>(x) * 0x9E3779B185EBCA87ULL) ^
                                  (static_cast<std::uint64_t>(y) * 0xC2B2AE3D27D4EB4FULL) ^
                                  (static_cast<std::uint64_t>(z) * 0x165667B19E3779F9ULL));
    return 2.0 * unit01(h) - 1.0;
  }

  std::uint64_t key_;
};

}  // namespace cavemap::sim::world
