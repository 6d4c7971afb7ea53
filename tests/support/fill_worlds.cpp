#include "fill_worlds.hpp"

#include <cmath>
#include <numbers>

#include "cavemap/mapping/cell_key.hpp"

namespace cavemap::test {
namespace {

using mapping::Vec3;

// Centreline samples this far apart: well under a cell, so every wall cell is hit.
constexpr double kStep = 0.025;

TunnelWorld straight(std::string name, double length, double width, double height) {
  TunnelWorld w;
  w.name = std::move(name);
  w.width_m = width;
  w.height_m = height;
  for (double s = 0; s <= length + 1e-9; s += kStep) {
    w.centre.push_back({0, s, 0});
    w.tangent.push_back({0, 1, 0});
  }
  return w;
}

// Calls f(point, is_wall) for samples of the cross-section at centreline index i: the wall band,
// up to half a cell outside the rectangle (walls, floor, ceiling), and when `inside`, the inside.
template <class F>
void cross_section(const TunnelWorld& w, std::size_t i, double res, bool inside, F&& f) {
  const Vec3 c = w.centre[i], t = w.tangent[i];
  const Vec3 n{-t.y, t.x, 0};  // to the left, horizontal
  const double half = w.width_m / 2, step = res / 3;
  const auto at = [&](double d, double h) { return c + n * d + Vec3{0, 0, h}; };
  for (const double out : {res / 6, res / 3, res / 2}) {
    for (double h = -out; h <= w.height_m + out + 1e-9; h += step) {
      f(at(-half - out, h), true);
      f(at(half + out, h), true);
    }
    for (double d = -half - out; d <= half + out + 1e-9; d += step) {
      f(at(d, -out), true);
      f(at(d, w.height_m + out), true);
    }
  }
  if (!inside) return;
  for (double h = step / 2; h < w.height_m; h += step) {
    for (double d = -half + step / 2; d < half; d += step) f(at(d, h), false);
  }
}

// A uniform number in [0, 1) per cell and seed (splitmix64): the same cell always draws the same.
double cell_noise(mapping::CellKey k, std::uint32_t seed) {
  std::uint64_t z = (static_cast<std::uint64_t>(static_cast<std::uint32_t>(k.x)) << 40) ^
                    (static_cast<std::uint64_t>(static_cast<std::uint32_t>(k.y)) << 20) ^
                    static_cast<std::uint32_t>(k.z) ^ (static_cast<std::uint64_t>(seed) << 56);
  z += 0x9e3779b97f4a7c15ULL;
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
  z ^= z >> 31;
  return static_cast<double>(z >> 11) * 0x1.0p-53;
}

}  // namespace

TunnelWorld corridor(double length_m, double width_m, double height_m) {
  return straight("corridor", length_m, width_m, height_m);
}

TunnelWorld canyon(double length_m, double width_m, double height_m) {
  return straight("canyon", length_m, width_m, height_m);
}

TunnelWorld bend(double leg_m, double radius_m, double width_m, double height_m) {
  TunnelWorld w;
  w.name = "bend";
  w.width_m = width_m;
  w.height_m = height_m;
  for (double s = 0; s < leg_m; s += kStep) {
    w.centre.push_back({0, s, 0});
    w.tangent.push_back({0, 1, 0});
  }
  // Turning right (clockwise seen from above) about (radius, leg).
  const double arc = radius_m * std::numbers::pi / 2;
  for (double s = 0; s < arc; s += kStep) {
    const double a = s / radius_m;
    w.centre.push_back({radius_m - radius_m * std::cos(a), leg_m + radius_m * std::sin(a), 0});
    w.tangent.push_back({std::sin(a), std::cos(a), 0});
  }
  for (double s = 0; s <= leg_m + 1e-9; s += kStep) {
    w.centre.push_back({radius_m + s, leg_m + radius_m, 0});
    w.tangent.push_back({1, 0, 0});
  }
  return w;
}

SyntheticSurvey survey(const TunnelWorld& world, const SurveyParams& p) {
  mapping::MapParams mp;
  mp.resolution_m = p.resolution_m;
  SyntheticSurvey s{mapping::OctreeMap(mp), mapping::OctreeMap(mp), {}, 0};
  const std::uint8_t wall = mp.scale.value_for(p.p_wall), free = mp.scale.value_for(p.p_free);
  const auto every = static_cast<std::size_t>(std::max(1.0, std::round(p.spacing_m / kStep)));
  std::size_t first = 0, last = 0;
  for (std::size_t i = 0; i < world.centre.size(); i += every) {
    if (s.track.empty()) first = i;
    last = i;
    s.track.push_back(world.centre[i] + Vec3{0, 0, world.height_m / 2});
    // Free first, then walls: a cell both inside and on the wall band is the wall. The noise is
    // per cell (a cell holds several samples): a missed wall cell stays unknown, a false echo
    // turns a free cell occupied.
    std::vector<mapping::CellKey> walls;
    cross_section(world, i, p.resolution_m, true, [&](Vec3 q, bool is_wall) {
      const auto k = mapping::cell_of(q, p.resolution_m);
      if (!k) return;
      if (is_wall) {
        if (p.dropout == 0 || cell_noise(*k, p.seed) >= p.dropout) walls.push_back(*k);
      } else if (p.speckle > 0 && cell_noise(*k, p.seed + 1) < p.speckle) {
        walls.push_back(*k);
      } else {
        s.measured.set(*k, free);
      }
    });
    for (const auto k : walls) s.measured.set(k, wall);
  }
  for (std::size_t i = first; i <= last; ++i) {
    cross_section(world, i, p.resolution_m, false, [&](Vec3 q, bool) {
      if (const auto k = mapping::cell_of(q, p.resolution_m)) {
        if (s.truth.get(*k) == mapping::kUnknownCell) ++s.truth_cells;
        s.truth.set(*k, 255);
      }
    });
  }
  return s;
}

FillScore score(const SyntheticSurvey& s, const mapping::MapSnapshot& fill, double threshold) {
  FillScore r;
  mapping::OctreeMap measured = s.measured;
  mapping::OctreeMap truth = s.truth;
  const mapping::MapSnapshot m = measured.snapshot(), t = truth.snapshot();
  auto mget = m.accessor();
  auto fget = fill.accessor();
  auto tget = t.accessor();
  const auto above = [&](std::uint8_t v) { return m.scale().probability(v) >= threshold; };
  std::uint64_t before = 0, after = 0, any = 0;
  t.for_each_brick([&](const mapping::BrickView<mapping::kDefaultBrickLog2>& b) {
    for (int i = 0; i < mapping::MapSnapshot::Geometry::kCells; ++i) {
      if (b.cells[i] == mapping::kUnknownCell) continue;
      const auto k = mapping::MapSnapshot::Geometry::cell_at(b.key, i);
      const std::uint8_t mv = mget.get(k);
      before += above(mv);
      const std::uint8_t fv = mv == mapping::kUnknownCell ? fget.get(k) : mapping::kUnknownCell;
      after += above(mv) || above(fv);
      any += above(mv) || fv > mapping::kUnknownCell;
    }
  });
  fill.for_each_brick([&](const mapping::BrickView<mapping::kDefaultBrickLog2>& b) {
    for (int i = 0; i < mapping::MapSnapshot::Geometry::kCells; ++i) {
      if (b.cells[i] == mapping::kUnknownCell) continue;
      ++r.filled;
      const auto k = mapping::MapSnapshot::Geometry::cell_at(b.key, i);
      bool near = false;
      for (int dz = -1; dz <= 1 && !near; ++dz) {
        for (int dy = -1; dy <= 1 && !near; ++dy) {
          for (int dx = -1; dx <= 1 && !near; ++dx) {
            near = tget.get({k.x + dx, k.y + dy, k.z + dz}) != mapping::kUnknownCell;
          }
        }
      }
      r.false_filled += !near;
    }
  });
  const double n = static_cast<double>(std::max<std::uint64_t>(s.truth_cells, 1));
  r.coverage_before = static_cast<double>(before) / n;
  r.coverage_after = static_cast<double>(after) / n;
  r.coverage_any = static_cast<double>(any) / n;
  r.false_fill_rate = static_cast<double>(r.false_filled) /
                      static_cast<double>(std::max<std::uint64_t>(r.filled, 1));
  return r;
}

}  // namespace cavemap::test
