#include "cavemap/sim/world/world.hpp"

#include <algorithm>
#include <cmath>

namespace cavemap::sim::world {
namespace {

thread_local int g_last_cast_steps = 0;

// The step of the finite differences behind the normals: far below a sonar bin (centimetres)
// and far above the SDF's rounding error.
constexpr double kGradientStep = 1e-4;

// sqrt(5) - 2: far from any simple fraction.
constexpr double kLatticeShift = 0.2360679774997897;

template <class F>
Vec3 gradient(const F& f, Vec3 p) {
  // The tetrahedral stencil (four evaluations at the corners of a tetrahedron around p):
  // second-order accurate like central differences, for two evaluations less.
  const double h = kGradientStep;
  const double a = f({p.x + h, p.y - h, p.z - h});
  const double b = f({p.x - h, p.y - h, p.z + h});
  const double c = f({p.x - h, p.y + h, p.z - h});
  const double d = f({p.x + h, p.y + h, p.z + h});
  return Vec3{a - b - c + d, -a - b + c + d, -a + b - c + d} * (1.0 / (4.0 * h));
}

// A leaf cube whose centre is farther from the surface than this many half-diagonals is not
// crossed by it, unless the surface's local slope exceeds it: the rough cave walls' true slope
// stays near 1 (the Lipschitz bound that keeps the tracer safe is a loose 2.4), so testing
// leaves against the bound would project twice as many cubes for nothing.
constexpr double kLeafSlope = 1.5;

}  // namespace

std::string_view to_string(Material m) {
  return kMaterialNames.name(m);
}

double World::wall_distance(Vec3 p) const {
  return std::abs(wall_signed_distance(p));
}

double World::water_distance(Vec3 p) const {
  // Water is open space below z = 0: the intersection of two regions, whose interior distance
  // is the smaller of the two.
  return std::min(wall_signed_distance(p), -p.z);
}

Material World::material_at(Vec3 p) const {
  return -p.z < wall_signed_distance(p) ? surface_material() : wall_material_at(p);
}

Vec3 World::water_normal_at(Vec3 p) const {
  return mapping::normalized(gradient([this](Vec3 q) { return water_distance(q); }, p));
}

Vec3 World::wall_normal_at(Vec3 p) const {
  return mapping::normalized(gradient([this](Vec3 q) { return wall_signed_distance(q); }, p));
}

double World::trace_distance(Vec3 p) const {
  return water_distance(p) / lipschitz();
}

int World::last_cast_steps() {
  return g_last_cast_steps;
}

std::optional<Hit> World::cast(Vec3 origin, Vec3 direction, double max_range,
                               const CastOptions& options) const {
  g_last_cast_steps = 0;
  if (water_distance(origin) <= 0.0) return std::nullopt;  // the origin is not in water
  return cast_from(origin, direction, 0.0, max_range, options);
}

std::optional<Hit> World::cast_from(Vec3 origin, Vec3 direction, double t0, double max_range,
                                    const CastOptions& options) const {
  g_last_cast_steps = 0;
  const Vec3 d = mapping::normalized(direction);
  if (mapping::norm(d) == 0.0 || !(max_range > 0.0) || !(t0 <= max_range)) return std::nullopt;
  double t = t0;
  if (!(options.relaxation > 1.0)) {
    for (int step = 0; step < options.max_steps; ++step) {
      const Vec3 p = origin + d * t;
      const double dist = trace_distance(p);
      ++g_last_cast_steps;
      if (dist < options.hit_epsilon_m) {
        return Hit{t, p, water_normal_at(p), material_at(p)};
      }
      t += dist;
      if (t > max_range) return std::nullopt;
    }
    return std::nullopt;
  }
  // Over-relaxed. Invariant: the ray is open water up to `from`, where the safe distance is
  // `safe_from`; t = from + step. A step longer than safe_from is kept when the safe ball at t
  // reaches back over it (safe_from + dist >= step), else it is taken back and made plainly.
  double from = t, safe_from = 0.0, step_len = 0.0;
  for (int step = 0; step < options.max_steps; ++step) {
    const Vec3 p = origin + d * t;
    const double dist = trace_distance(p);
    ++g_last_cast_steps;
    if (step_len > safe_from && safe_from + dist < step_len) {
      t = from + safe_from;  // a plain step from `from`: inside its own safe ball
      step_len = safe_from;
      if (t > max_range) return std::nullopt;
      continue;
    }
    if (dist < options.hit_epsilon_m) {
      return Hit{t, p, water_normal_at(p), material_at(p)};
    }
    from = t;
    safe_from = dist;
    step_len = options.relaxation * dist;
    t = from + step_len;
    if (t > max_range) {
      // Open water up to the range only if the ball at the range reaches back to `from`.
      if (max_range - from <= safe_from) return std::nullopt;
      const double at_range = trace_distance(origin + d * max_range);
      ++g_last_cast_steps;
      if (safe_from + at_range >= max_range - from) return std::nullopt;
      t = from + safe_from;
      step_len = safe_from;
    }
  }
  return std::nullopt;
}

std::vector<SurfaceSample> World::sample_walls(double spacing_m) const {
  std::vector<SurfaceSample> out;
  if (!(spacing_m > 0.0)) return out;
  const Aabb b = truth_bounds();
  const double lip = lipschitz();
  const auto f = [this](Vec3 q) { return wall_signed_distance(q); };
  // Root cubes of spacing * 2^k, at least 4 m, tile the bounds; an octree descent skips every
  // cube the surface cannot reach (|f(centre)| > lipschitz * half-diagonal).
  double root = spacing_m;
  while (root < 4.0) root *= 2.0;
  const auto count = [&](double lo, double hi) {
    return static_cast<long>(std::ceil((hi - lo) / root));
  };
  // The lattice starts a little below the box by an irrational fraction of the spacing, so
  // that its cube faces do not coincide with a world's round-numbered planes (a wall on a
  // face would be sampled from both sides, or from neither).
  const double shift = kLatticeShift * spacing_m;
  const Vec3 lo{b.lo.x - shift, b.lo.y - shift, b.lo.z - shift};
  const long nx = count(lo.x, b.hi.x), ny = count(lo.y, b.hi.y), nz = count(lo.z, b.hi.z);
  const double half_diagonal = std::sqrt(3.0) / 2.0;

  const auto leaf = [&](Vec3 c) {
    Vec3 p = c;
    Vec3 g;
    for (int i = 0; i < 4; ++i) {  // Newton steps onto the zero set
      const double v = f(p);
      g = gradient(f, p);
      const double gg = mapping::dot(g, g);
      if (gg < 1e-12) return;
      p = p - g * (v / gg);
      if (std::abs(v) < 1e-6) break;  // converged (an exact SDF needs one step)
    }
    const double h = spacing_m / 2.0;
    if (std::abs(f(p)) > 1e-3) return;
    if (p.x < c.x - h || p.x >= c.x + h || p.y < c.y - h || p.y >= c.y + h || p.z < c.z - h ||
        p.z >= c.z + h)
      return;
    if (!(p.z < 0.0) || !in_truth_region(p)) return;
    const Vec3 n = mapping::normalized(g);
    const double n_inf = std::max({std::abs(n.x), std::abs(n.y), std::abs(n.z)});
    out.push_back({p, n, spacing_m * spacing_m * n_inf, wall_material_at(p)});
  };

  const auto descend = [&](const auto& self, Vec3 c, double size) -> void {
    const double fc = std::abs(f(c));
    if (size <= spacing_m * (1.0 + 1e-9)) {
      if (fc <= std::min(lip, kLeafSlope) * size * half_diagonal) leaf(c);
      return;
    }
    if (fc > lip * size * half_diagonal) return;
    const double q = size / 4.0;
    for (int i = 0; i < 8; ++i) {
      self(self, Vec3{c.x + ((i & 1) ? q : -q), c.y + ((i & 2) ? q : -q), c.z + ((i & 4) ? q : -q)},
           size / 2.0);
    }
  };
  for (long k = 0; k < nz; ++k)
    for (long j = 0; j < ny; ++j)
      for (long i = 0; i < nx; ++i) {
        const Vec3 c{lo.x + (static_cast<double>(i) + 0.5) * root,
                     lo.y + (static_cast<double>(j) + 0.5) * root,
                     lo.z + (static_cast<double>(k) + 0.5) * root};
        descend(descend, c, root);
      }
  return out;
}

}  // namespace cavemap::sim::world
