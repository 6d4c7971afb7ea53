#pragma once
// Exact signed distance functions of the shapes the worlds are built from (the formulas are
// Inigo Quilez's, "2D/3D distance functions"). Convention here: negative inside the shape.

#include <algorithm>
#include <cmath>
#include <span>

#include "cavemap/mapping/vec3.hpp"

namespace cavemap::sim::world::sdf {

using mapping::Vec3;

struct Vec2 {
  double x = 0.0, y = 0.0;
};

// Signed distance to a simple polygon (any orientation), negative inside. Exact.
[[nodiscard]] inline double polygon(Vec2 p, std::span<const Vec2> v) {
  const auto dot2 = [](Vec2 a, Vec2 b) { return a.x * b.x + a.y * b.y; };
  double d = dot2({p.x - v[0].x, p.y - v[0].y}, {p.x - v[0].x, p.y - v[0].y});
  double s = 1.0;
  for (std::size_t i = 0, j = v.size() - 1; i < v.size(); j = i, ++i) {
    const Vec2 e{v[j].x - v[i].x, v[j].y - v[i].y};
    const Vec2 w{p.x - v[i].x, p.y - v[i].y};
    const double t = std::clamp(dot2(w, e) / dot2(e, e), 0.0, 1.0);
    const Vec2 b{w.x - e.x * t, w.y - e.y * t};
    d = std::min(d, dot2(b, b));
    const bool c1 = p.y >= v[i].y, c2 = p.y<v[j].y, c3 = e.x * w.y> e.y * w.x;
    if ((c1 && c2 && c3) || (!c1 && !c2 && !c3)) s = -s;
  }
  return s * std::sqrt(d);
}

// The signed distance to the Cartesian product A x B of two sets, from the signed distances a
// and b to A and to B in their own subspaces. Exact: outside, the squared distances add;
// inside, the nearer boundary wins.
[[nodiscard]] inline double product(double a, double b) {
  if (a <= 0.0 && b <= 0.0) return std::max(a, b);
  const double pa = std::max(a, 0.0), pb = std::max(b, 0.0);
  return std::sqrt(pa * pa + pb * pb);
}

// A box of half-extents h with edges rounded by r (r <= min(h)), centred at the origin. Exact.
[[nodiscard]] inline double round_box(Vec3 q, Vec3 h, double r) {
  const Vec3 d{std::abs(q.x) - h.x + r, std::abs(q.y) - h.y + r, std::abs(q.z) - h.z + r};
  const Vec3 o{std::max(d.x, 0.0), std::max(d.y, 0.0), std::max(d.z, 0.0)};
  return mapping::norm(o) + std::min(std::max({d.x, d.y, d.z}), 0.0) - r;
}

}  // namespace cavemap::sim::world::sdf
