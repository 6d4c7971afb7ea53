#include "cavemap/mapping/tunnel_direction.hpp"

#include <algorithm>
#include <cmath>

namespace cavemap::mapping::fill {
namespace {

// A window with fewer points than this has no meaningful axis: the whole set's is used.
constexpr double kMinWindowPoints = 3;
// Points per track segment at most (densify()).
constexpr double kMaxPerSegment = 65536;

Vec2 unit(Vec2 d) {
  const double n = std::hypot(d.u, d.v);
  return n > 0 ? Vec2{d.u / n, d.v / n} : Vec2{};
}

}  // namespace

void DirectionField::Moments::add_shifted(const Moments& m, Vec2 s) {
  n += m.n;
  su += m.su + m.n * s.u;
  sv += m.sv + m.n * s.v;
  suu += m.suu + 2 * s.u * m.su + m.n * s.u * s.u;
  suv += m.suv + s.u * m.sv + s.v * m.su + m.n * s.u * s.v;
  svv += m.svv + 2 * s.v * m.sv + m.n * s.v * s.v;
}

std::uint64_t DirectionField::tile_key(std::int64_t tu, std::int64_t tv) {
  return (static_cast<std::uint64_t>(tu) << 32) ^ (static_cast<std::uint64_t>(tv) & 0xffffffffU);
}

Vec2 DirectionField::principal_axis(const Moments& m) {
  if (m.n < kMinWindowPoints) return {};
  const double mu = m.su / m.n, mv = m.sv / m.n;
  const double a = m.suu / m.n - mu * mu, b = m.suv / m.n - mu * mv, c = m.svv / m.n - mv * mv;
  if (a + c <= 1e-12) return {};  // every point in one place
  // The major axis of the 2×2 covariance [[a, b], [b, c]].
  const double theta = 0.5 * std::atan2(2 * b, a - c);
  return {std::cos(theta), std::sin(theta)};
}

DirectionField DirectionField::constant(Vec2 direction) {
  DirectionField f;
  f.constant_ = true;
  f.direction_ = unit(direction);
  return f;
}

DirectionField DirectionField::from_points(std::span<const Vec2> points, double tile_cells) {
  DirectionField f;
  f.constant_ = false;
  f.tile_ = tile_cells > 0 ? tile_cells : 1.0;
  Moments global;
  const Vec2 origin = points.empty() ? Vec2{} : points.front();
  for (const Vec2 p : points) {
    const auto tu = static_cast<std::int64_t>(std::floor(p.u / f.tile_));
    const auto tv = static_cast<std::int64_t>(std::floor(p.v / f.tile_));
    const Vec2 corner{static_cast<double>(tu) * f.tile_, static_cast<double>(tv) * f.tile_};
    f.tiles_[tile_key(tu, tv)].add(p - corner);
    global.add(p - origin);
  }
  f.global_axis_ = principal_axis(global);
  return f;
}

Vec2 DirectionField::at(Vec2 p) const {
  if (constant_) return direction_;
  const auto tu = static_cast<std::int64_t>(std::floor(p.u / tile_));
  const auto tv = static_cast<std::int64_t>(std::floor(p.v / tile_));
  const Vec2 base{static_cast<double>(tu - 1) * tile_, static_cast<double>(tv - 1) * tile_};
  Moments window;
  for (std::int64_t dv = -1; dv <= 1; ++dv) {
    for (std::int64_t du = -1; du <= 1; ++du) {
      const auto it = tiles_.find(tile_key(tu + du, tv + dv));
      if (it == tiles_.end()) continue;
      const Vec2 corner{static_cast<double>(tu + du) * tile_, static_cast<double>(tv + dv) * tile_};
      window.add_shifted(it->second, corner - base);
    }
  }
  const Vec2 axis = principal_axis(window);
  return axis.u == 0 && axis.v == 0 ? global_axis_ : axis;
}

std::vector<Vec2> DirectionField::densify(std::span<const Vec2> polyline, double step) {
  std::vector<Vec2> out;
  if (polyline.empty()) return out;
  out.push_back(polyline.front());
  for (std::size_t i = 1; i < polyline.size(); ++i) {
    const Vec2 a = polyline[i - 1], b = polyline[i];
    const double len = std::hypot(b.u - a.u, b.v - a.v);
    // Bounded per segment: a wild track point (a pose bug) must not allocate without limit.
    const double wanted = std::ceil(len / (step > 0 ? step : 1.0));
    const auto n = static_cast<std::size_t>(
        std::isfinite(wanted) ? std::clamp(wanted, 1.0, kMaxPerSegment) : 1.0);
    for (std::size_t k = 1; k <= n; ++k) {
      const double t = static_cast<double>(k) / static_cast<double>(n);
      out.push_back(a + (b - a) * t);
    }
  }
  return out;
}

}  // namespace cavemap::mapping::fill
