#include "pool_scene.hpp"

#include <algorithm>
#include <cmath>

namespace cavemap::test {
namespace {

// splitmix64: a tiny, well-mixed counter-based generator, so each bin's noise depends only on
// (seed, ping, bin) and not on how many pings came before.
std::uint64_t mix(std::uint64_t x) {
  x += 0x9E3779B97F4A7C15ULL;
  x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ULL;
  x = (x ^ (x >> 27)) * 0x94D049BB133111EBULL;
  return x ^ (x >> 31);
}

double unit(std::uint64_t x) {  // [0, 1)
  return static_cast<double>(x >> 11) * (1.0 / 9007199254740992.0);
}

}  // namespace

double PoolScene::wall_distance(double angle_rad) const {
  // Ray p + t d from the head, |p + t d| = R, t > 0; the head is inside the pool.
  const double dx = std::cos(angle_rad);
  const double dy = std::sin(angle_rad);
  const double px = options_.head_x_m;
  const double py = options_.head_y_m;
  const double b = px * dx + py * dy;
  const double c = px * px + py * py - options_.radius_m * options_.radius_m;
  const double disc = b * b - c;
  if (disc < 0.0) return 0.0;  // only when the head is outside the pool
  return -b + std::sqrt(disc);
}

void PoolScene::render(const sim::SceneRequest& r, std::span<std::uint8_t> out) {
  const double wall = wall_distance(r.angle_rad);
  const std::uint64_t ping_key =
      mix(options_.seed ^ mix(r.ping_index) ^ (std::uint64_t{r.bearing} << 48));
  for (std::size_t i = 0; i < out.size(); ++i) {
    const double range = (static_cast<double>(i) + 0.5) * r.bin_length_m;
    const double noise = unit(mix(ping_key + i));
    double v = options_.speckle * noise;
    v += options_.near_field_peak * std::exp(-range / options_.near_field_decay_m) *
         (0.5 + 0.5 * unit(mix(ping_key ^ (i * 0x5851F42D4C957F2DULL))));
    const double off = (range - wall) / options_.wall_sigma_m;
    v += options_.wall_peak * std::exp(-0.5 * off * off) * (0.85 + 0.3 * noise);
    if (range > wall + 3.0 * options_.wall_sigma_m) v *= options_.shadow;
    out[i] = static_cast<std::uint8_t>(std::clamp(std::lround(v), 0L, 255L));
  }
}

}  // namespace cavemap::test
