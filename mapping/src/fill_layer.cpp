#include "cavemap/mapping/fill_layer.hpp"
#include "cavemap/mapping/vec3.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <tuple>
#include <unordered_map>

namespace cavemap::mapping::fill {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

std::uint64_t pack(std::int32_t u, std::int32_t v) {
  return (static_cast<std::uint64_t>(static_cast<std::uint32_t>(v)) << 32) |
         static_cast<std::uint32_t>(u);
}

// Union-find with path halving and union by index (the smaller index is the root), so the
// clusters come out in the order of their first cell.
std::uint32_t find_root(std::vector<std::uint32_t>& parent, std::uint32_t i) {
  while (parent[i] != i) {
    parent[i] = parent[parent[i]];
    i = parent[i];
  }
  return i;
}

}  // namespace

std::int32_t LayerFrame::layer_of(CellKey k) const {
  return axis == FillAxis::z ? k.z : axis == FillAxis::x ? k.x : k.y;
}

LayerCell LayerFrame::in_layer(CellKey k, std::uint8_t value) const {
  switch (axis) {
    case FillAxis::x:
      return {k.y, k.z, value};
    case FillAxis::y:
      return {k.z, k.x, value};
    case FillAxis::z:
      break;
  }
  return {k.x, k.y, value};
}

CellKey LayerFrame::key(std::int32_t layer, std::int32_t u, std::int32_t v) const {
  switch (axis) {
    case FillAxis::x:
      return {layer, u, v};
    case FillAxis::y:
      return {v, layer, u};
    case FillAxis::z:
      break;
  }
  return {u, v, layer};
}

Vec2 LayerFrame::project(Vec3 d) const {
  switch (axis) {
    case FillAxis::x:
      return {d.y, d.z};
    case FillAxis::y:
      return {d.z, d.x};
    case FillAxis::z:
      break;
  }
  return {d.x, d.y};
}

double LayerFrame::normal(Vec3 d) const {
  return axis == FillAxis::z ? d.z : axis == FillAxis::x ? d.x : d.y;
}

std::vector<Cluster> cluster_layer(std::vector<LayerCell> cells, double radius_cells,
                                   std::uint32_t min_cells, const LogOddsScale& scale) {
  std::sort(cells.begin(), cells.end(), [](const LayerCell& a, const LayerCell& b) {
    return std::tie(a.v, a.u) < std::tie(b.v, b.u);
  });
  // The neighbourhood: offsets within the radius, the forward half only (each pair once).
  const double r2 = radius_cells * radius_cells + 1e-9;
  const auto reach = static_cast<std::int32_t>(std::floor(radius_cells + 1e-9));
  std::vector<std::pair<std::int32_t, std::int32_t>> offsets;
  for (std::int32_t dv = 0; dv <= reach; ++dv) {
    for (std::int32_t du = -reach; du <= reach; ++du) {
      if (dv == 0 && du <= 0) continue;
      if (static_cast<double>(du * du + dv * dv) <= r2) offsets.emplace_back(du, dv);
    }
  }
  std::unordered_map<std::uint64_t, std::uint32_t> index;
  index.reserve(cells.size() * 2);
  for (std::uint32_t i = 0; i < cells.size(); ++i) index.emplace(pack(cells[i].u, cells[i].v), i);

  std::vector<std::uint32_t> parent(cells.size());
  std::iota(parent.begin(), parent.end(), 0U);
  for (std::uint32_t i = 0; i < cells.size(); ++i) {
    for (const auto& [du, dv] : offsets) {
      // Offsets that leave the int32 lattice have no cell there.
      const std::int64_t u = std::int64_t{cells[i].u} + du, v = std::int64_t{cells[i].v} + dv;
      if (u > INT32_MAX || u < INT32_MIN || v > INT32_MAX) continue;
      const auto it = index.find(pack(static_cast<std::int32_t>(u), static_cast<std::int32_t>(v)));
      if (it == index.end()) continue;
      const std::uint32_t a = find_root(parent, i), b = find_root(parent, it->second);
      if (a != b) parent[std::max(a, b)] = std::min(a, b);
    }
  }

  std::vector<Cluster> clusters;
  std::vector<std::uint32_t> slot(cells.size(), UINT32_MAX);
  std::vector<double> p_sum;
  for (std::uint32_t i = 0; i < cells.size(); ++i) {
    const std::uint32_t root = find_root(parent, i);
    if (slot[root] == UINT32_MAX) {
      slot[root] = static_cast<std::uint32_t>(clusters.size());
      clusters.emplace_back();
      p_sum.push_back(0);
    }
    Cluster& c = clusters[slot[root]];
    c.cells.push_back(cells[i]);
    c.centroid =
        c.centroid + Vec2{static_cast<double>(cells[i].u), static_cast<double>(cells[i].v)};
    p_sum[slot[root]] += scale.probability(cells[i].value);
  }
  std::vector<Cluster> kept;
  for (std::size_t k = 0; k < clusters.size(); ++k) {
    Cluster& c = clusters[k];
    if (c.cells.size() < min_cells) continue;
    const auto n = static_cast<double>(c.cells.size());
    c.centroid = c.centroid * (1.0 / n);
    c.mean_probability = p_sum[k] / n;
    kept.push_back(std::move(c));
  }
  return kept;
}

std::vector<Pair> pair_clusters(const std::vector<Cluster>& clusters,
                                const DirectionField2D& direction, double cutoff_deg,
                                double max_gap_cells, bool brute_force, PairingStats& stats) {
  struct Candidate {
    double distance;
    std::size_t a, b;
  };
  const double cos_cutoff = std::cos(cutoff_deg * kRadPerDegree);
  std::vector<Candidate> candidates;
  const auto consider = [&](std::size_t a, std::size_t b) {
    const Vec2 d = clusters[b].centroid - clusters[a].centroid;
    const double len = std::hypot(d.u, d.v);
    if (len > max_gap_cells || len == 0.0) return;
    const Vec2 star = direction((clusters[a].centroid + clusters[b].centroid) * 0.5);
    const double star_len = std::hypot(star.u, star.v);
    if (star_len < 1e-9) {
      ++stats.no_direction;
      return;
    }
    // The thesis's angle, acos(|V·V*| / (|V| |V*|)), compared through its cosine.
    if (std::abs(dot(d, star)) < cos_cutoff * len * star_len) {
      ++stats.rejected_angle;
      return;
    }
    candidates.push_back({len, a, b});
  };

  if (brute_force) {
    for (std::size_t a = 0; a < clusters.size(); ++a) {
      for (std::size_t b = a + 1; b < clusters.size(); ++b) consider(a, b);
    }
  } else {
    // Buckets of max_gap: a partner can only be in the 3×3 buckets around a cluster.
    const double bucket = std::max(max_gap_cells, 1.0);
    const auto key_of = [&](Vec2 c) {
      return pack(static_cast<std::int32_t>(std::floor(c.u / bucket)),
                  static_cast<std::int32_t>(std::floor(c.v / bucket)));
    };
    std::unordered_map<std::uint64_t, std::vector<std::size_t>> grid;
    for (std::size_t i = 0; i < clusters.size(); ++i)
      grid[key_of(clusters[i].centroid)].push_back(i);
    for (std::size_t a = 0; a < clusters.size(); ++a) {
      const Vec2 c = clusters[a].centroid;
      const auto bu = static_cast<std::int32_t>(std::floor(c.u / bucket));
      const auto bv = static_cast<std::int32_t>(std::floor(c.v / bucket));
      for (std::int32_t dv = -1; dv <= 1; ++dv) {
        for (std::int32_t du = -1; du <= 1; ++du) {
          const auto it = grid.find(pack(bu + du, bv + dv));
          if (it == grid.end()) continue;
          for (const std::size_t b : it->second) {
            if (b > a) consider(a, b);
          }
        }
      }
    }
  }
  // Nearest first; ties in index order, so both searches give the same pairs.
  std::sort(candidates.begin(), candidates.end(), [](const Candidate& x, const Candidate& y) {
    return std::tie(x.distance, x.a, x.b) < std::tie(y.distance, y.a, y.b);
  });
  // Each cluster: one partner ahead and one behind, along V* at the cluster itself (V*'s sign
  // is arbitrary and may differ between places, so each cluster judges its own sides).
  std::vector<std::uint8_t> taken(clusters.size(), 0);  // bit 0 ahead, bit 1 behind
  const auto side = [&](std::size_t self, std::size_t other) -> std::uint8_t {
    const Vec2 star = direction(clusters[self].centroid);
    return dot(clusters[other].centroid - clusters[self].centroid, star) >= 0 ? 1 : 2;
  };
  std::vector<Pair> pairs;
  for (const Candidate& c : candidates) {
    const std::uint8_t sa = side(c.a, c.b), sb = side(c.b, c.a);
    if ((taken[c.a] & sa) != 0 || (taken[c.b] & sb) != 0) {
      ++stats.rejected_taken;
      continue;
    }
    taken[c.a] |= sa;
    taken[c.b] |= sb;
    pairs.push_back(sa == 1 ? Pair{c.a, c.b} : Pair{c.b, c.a});
  }
  return pairs;
}

std::vector<Vec2> pair_corners(const Cluster& first, const Cluster& second) {
  const Vec2 d = second.centroid - first.centroid;
  const double len = std::hypot(d.u, d.v);
  const Vec2 across = len > 0 ? Vec2{-d.v / len, d.u / len} : Vec2{0, 1};
  // Figure 13 with its slip fixed: the running extremes are updated as they are found.
  const auto extremes = [&](const Cluster& c) {
    Vec2 hi{}, lo{};
    double w_hi = -kInf, w_lo = kInf;
    for (const LayerCell& cell : c.cells) {
      const Vec2 p{static_cast<double>(cell.u), static_cast<double>(cell.v)};
      const double w = dot(p - first.centroid, across);
      if (w > w_hi) w_hi = w, hi = p;
      if (w < w_lo) w_lo = w, lo = p;
    }
    return std::pair{hi, lo};
  };
  const auto [a_hi, a_lo] = extremes(first);
  const auto [b_hi, b_lo] = extremes(second);
  return {a_hi, b_hi, b_lo, a_lo};
}

std::vector<RowSpan> polygon_rows(const std::vector<Vec2>& corners) {
  std::vector<RowSpan> rows;
  if (corners.empty()) return rows;
  // The convex hull (Andrew's monotone chain), so the corners' order cannot twist the shape.
  std::vector<Vec2> pts = corners;
  std::sort(pts.begin(), pts.end(),
            [](Vec2 a, Vec2 b) { return std::tie(a.u, a.v) < std::tie(b.u, b.v); });
  pts.erase(
      std::unique(pts.begin(), pts.end(), [](Vec2 a, Vec2 b) { return a.u == b.u && a.v == b.v; }),
      pts.end());
  std::vector<Vec2> hull;
  if (pts.size() <= 2) {
    hull = pts;
  } else {
    std::vector<Vec2> h(2 * pts.size());
    std::size_t k = 0;
    for (const Vec2 p : pts) {
      while (k >= 2 && cross(h[k - 1] - h[k - 2], p - h[k - 2]) <= 0) --k;
      h[k++] = p;
    }
    for (std::size_t i = pts.size() - 1, lower = k + 1; i-- > 0;) {
      while (k >= lower && cross(h[k - 1] - h[k - 2], pts[i] - h[k - 2]) <= 0) --k;
      h[k++] = pts[i];
    }
    h.resize(k - 1);
    hull = std::move(h);
  }
  double v_min = kInf, v_max = -kInf;
  for (const Vec2 p : hull) v_min = std::min(v_min, p.v), v_max = std::max(v_max, p.v);
  // Rows whose strip [v − ½, v + ½] meets the hull other than at its edge only.
  const auto first_row = static_cast<std::int32_t>(std::floor(v_min - 0.5) + 1);
  const auto last_row = static_cast<std::int32_t>(std::ceil(v_max + 0.5) - 1);
  // 64-bit counters: a row or column at INT32_MAX must end the loop, not overflow it.
  for (std::int64_t v = first_row; v <= last_row; ++v) {
    const double y0 = static_cast<double>(v) - 0.5, y1 = static_cast<double>(v) + 0.5;
    double x_lo = kInf, x_hi = -kInf;
    const auto take = [&](double x) { x_lo = std::min(x_lo, x), x_hi = std::max(x_hi, x); };
    const std::size_t n = hull.size();
    for (std::size_t i = 0; i < n; ++i) {
      const Vec2 p = hull[i], q = hull[(i + 1) % n];
      if (p.v >= y0 && p.v <= y1) take(p.u);
      if (p.v == q.v) continue;
      // The edge's part inside the strip: its ends where it crosses y0 and y1.
      for (const double y : {y0, y1}) {
        const double t = (y - p.v) / (q.v - p.v);
        if (t >= 0 && t <= 1) take(p.u + t * (q.u - p.u));
      }
    }
    if (x_lo > x_hi) continue;
    rows.push_back({static_cast<std::int32_t>(v),
                    static_cast<std::int32_t>(std::floor(x_lo - 0.5) + 1),
                    static_cast<std::int32_t>(std::ceil(x_hi + 0.5) - 1)});
  }
  return rows;
}

std::uint8_t interpolate(const Cluster& first, const Cluster& second, Vec2 at, double resolution_m,
                         const FillParams& params, const LogOddsScale& scale) {
  const Vec2 d = second.centroid - first.centroid;
  const double len2 = dot(d, d);
  const double i = len2 > 0 ? std::clamp(dot(at - first.centroid, d) / len2, 0.0, 1.0) : 0.0;
  // The thesis's linear formula without its "/2", which halved every value (docs/method.md, "Slips
  // in the thesis").
  const double p = first.mean_probability * (1 - i) + second.mean_probability * i;
  const std::uint8_t linear = scale.value_for(std::clamp(p, 1e-6, 1 - 1e-6));
  if (params.interpolation == FillInterpolation::linear) return linear;
  // Confidence: the evidence's log-odds fade with the distance to the nearer cluster.
  const double gap_m = std::sqrt(len2) * resolution_m;
  const double dist_m = std::min(i, 1 - i) * gap_m;
  const double w = std::exp(-dist_m / params.confidence_length_m);
  const double value = 128.0 + (static_cast<double>(linear) - 128.0) * w;
  return static_cast<std::uint8_t>(std::clamp(std::round(value), 0.0, 255.0));
}

}  // namespace cavemap::mapping::fill
