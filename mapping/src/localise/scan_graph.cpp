#include "cavemap/mapping/localise/scan_graph.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "cavemap/mapping/cell_key.hpp"
#include "cavemap/mapping/localise/ping_likelihood.hpp"
#include "cavemap/mapping/localise/scan_match.hpp"
#include "cavemap/mapping/localise/scan_segmenter.hpp"
#include "cavemap/mapping/octree_map.hpp"

namespace cavemap::mapping::localise {
namespace {

struct Scan {
  std::size_t begin = 0, end = 0;  // its pings
  std::vector<Vec3> motion;        // each ping's shift onto the scan's fitted line
  std::vector<Vec3> points;        // its returns, placed on that line
  std::vector<Vec3> normals;       // ... and the scan plane's normal at each
  Vec3 pivot;                      // the mean of its fitted positions
  Vec3 lo, hi;                     // the points' bounds
  double t_s = 0.0;                // its middle ping's time
  double sigma_m = 0.0;            // the estimator's horizontal sigma (the prior's), mean
};

// One pair's measurement: corrections[later] − corrections[earlier] = c, with information info.
struct Pair {
  std::size_t earlier = 0, later = 0;
  double cx = 0.0, cy = 0.0;
  double ixx = 0.0, ixy = 0.0, iyy = 0.0;
  double weight = 1.0;
  int constrained_axes = 0;
};

double seconds(std::int64_t t_ns) {
  return static_cast<double>(t_ns) * 1e-9;
}

// Solves the dense symmetric positive-definite system a·x = b in place (Cholesky); false if a is
// not positive definite.
bool solve_spd(std::vector<double>& a, std::vector<double>& b, std::size_t n) {
  for (std::size_t j = 0; j < n; ++j) {
    double d = a[j * n + j];
    for (std::size_t k = 0; k < j; ++k) d -= a[j * n + k] * a[j * n + k];
    if (!(d > 0.0)) return false;
    const double l = std::sqrt(d);
    a[j * n + j] = l;
    for (std::size_t i = j + 1; i < n; ++i) {
      double s = a[i * n + j];
      for (std::size_t k = 0; k < j; ++k) s -= a[i * n + k] * a[j * n + k];
      a[i * n + j] = s / l;
    }
  }
  for (std::size_t i = 0; i < n; ++i) {  // L·y = b
    double s = b[i];
    for (std::size_t k = 0; k < i; ++k) s -= a[i * n + k] * b[k];
    b[i] = s / a[i * n + i];
  }
  for (std::size_t i = n; i-- > 0;) {  // Lᵀ·x = y
    double s = b[i];
    for (std::size_t k = i + 1; k < n; ++k) s -= a[k * n + i] * b[k];
    b[i] = s / a[i * n + i];
  }
  return true;
}

class GraphBuilder {
 public:
  GraphBuilder(const std::vector<PlacedRay>& rays, const std::vector<pose::RovState>& states,
               const LocaliseConfig& config, const MapParams& map_params)
      : rays_(rays),
        states_(states),
        config_(config),
        graph_(config.scan_graph),
        map_params_(map_params) {}

  std::vector<PoseOffset> solve(ScanGraphReport& report) {
    cut_into_scans();
    report.scans = scans_.size();
    std::vector<Vec3> corrections(scans_.size());
    const std::size_t block = std::max<std::size_t>(graph_.max_scans, 1);
    for (std::size_t first = 0; first < scans_.size(); first += block) {
      const std::size_t last = std::min(scans_.size(), first + block);
      ++report.blocks;
      std::vector<Pair> pairs = match_pairs(first, last, report);
      solve_block(first, last, pairs, corrections, report);
    }
    for (std::size_t k = 0; k < scans_.size(); ++k) {
      report.nodes.push_back({scans_[k].begin, scans_[k].end, corrections[k]});
    }
    return per_ping(corrections);
  }

 private:
  void cut_into_scans() {
    PingLikelihood reader(config_.likelihood, map_params_.scale, map_params_.resolution_m);
    ScanSegmenter segmenter(config_.scan_match);
    returns_.assign(rays_.size(), std::numeric_limits<double>::quiet_NaN());
    std::size_t begin = 0;
    for (std::size_t i = 0; i < rays_.size(); ++i) {
      const PingMeasurement m = reader.read(rays_[i]);
      if (m.usable && m.return_m) returns_[i] = *m.return_m;
      const ScanSegmenter::Step step = segmenter.add(rays_[i], states_[i]);
      if (step.broke) begin = i;
      if (step.completed) {
        add_scan(begin, i + 1);
        begin = i + 1;
      }
    }
  }

  void add_scan(std::size_t begin, std::size_t end) {
    Scan s;
    s.begin = begin;
    s.end = end;
    std::vector<pose::RovState> st(states_.begin() + static_cast<std::ptrdiff_t>(begin),
                                   states_.begin() + static_cast<std::ptrdiff_t>(end));
    s.motion = graph_.fit_scan_motion ? scan_motion_offsets(st) : std::vector<Vec3>(st.size());
    constexpr double kInf = std::numeric_limits<double>::infinity();
    s.lo = {kInf, kInf, kInf};
    s.hi = {-kInf, -kInf, -kInf};
    double sigma = 0.0;
    const double offset_m = config_.likelihood.return_offset_m;
    PlacedRay placed;
    for (std::size_t i = begin; i < end; ++i) {
      const Vec3 shift = s.motion[i - begin];
      s.pivot = s.pivot + states_[i].position + shift;
      sigma += prior_sigmas(config_, states_[i]).horizontal_m;
      if (std::isnan(returns_[i])) continue;
      correct_geometry(rays_[i], states_[i], PoseOffset{shift, 0.0}, placed);
      const Vec3 p =
          placed.origin + normalized(placed.direction) * std::max(0.0, returns_[i] + offset_m);
      if (!(std::isfinite(p.x) && std::isfinite(p.y) && std::isfinite(p.z))) continue;
      s.points.push_back(p);
      s.normals.push_back(normalized(placed.plane_normal));
      s.lo = {std::min(s.lo.x, p.x), std::min(s.lo.y, p.y), std::min(s.lo.z, p.z)};
      s.hi = {std::max(s.hi.x, p.x), std::max(s.hi.y, p.y), std::max(s.hi.z, p.z)};
    }
    const double n = static_cast<double>(end - begin);
    s.pivot = s.pivot * (1.0 / n);
    s.sigma_m = sigma / n;
    s.t_s = seconds(states_[(begin + end) / 2].t_ns);
    // A scan with a state that is not finite makes no node (its pings are interpolated).
    const bool finite = std::isfinite(s.pivot.x) && std::isfinite(s.pivot.y) &&
                        std::isfinite(s.sigma_m) && std::isfinite(s.t_s);
    if (finite && s.points.size() >= config_.scan_match.match.min_points &&
        plane_is_matched(graph_.planes, rays_[begin])) {
      scans_.push_back(std::move(s));
    }
  }

  // The surfaces a scan saw, for the later scans to be matched against: its returns, each
  // drawn on through `band_m` either side of the scan plane (a wall seen in one scan plane is
  // taken to go on a little above and below it, so that scans at other depths, or cross-sections
  // a little along a passage, meet it).
  OctreeMap map_of(const Scan& s) const {
    OctreeMap map(map_params_);
    const double res = map_params_.resolution_m;
    const int steps = static_cast<int>(std::ceil(graph_.band_m / res));
    for (std::size_t k = 0; k < s.points.size(); ++k) {
      for (int j = -steps; j <= steps; ++j) {
        if (const auto key = cell_of(s.points[k] + s.normals[k] * (j * res), res)) {
          map.set(*key, 255);
        }
      }
    }
    return map;
  }

  // The earlier scans a scan is matched against: those whose points' bounds, widened by the
  // search window, overlap its own, nearest first, at most max_pairs_per_scan.
  std::vector<Pair> match_pairs(std::size_t first, std::size_t last, ScanGraphReport& report) {
    std::vector<std::vector<std::size_t>> partners(last - first);
    const double margin = config_.scan_match.match.max_search_m;
    const auto overlaps = [&](const Scan& a, const Scan& b) {
      return a.lo.x - margin <= b.hi.x && b.lo.x - margin <= a.hi.x && a.lo.y - margin <= b.hi.y &&
             b.lo.y - margin <= a.hi.y;
    };
    for (std::size_t i = first; i < last; ++i) {
      std::vector<std::pair<double, std::size_t>> near;
      for (std::size_t j = first; j < i; ++j) {
        const Vec3 d = scans_[i].pivot - scans_[j].pivot;
        const double distance = std::hypot(d.x, d.y);
        if (distance <= graph_.max_pair_distance_m && overlaps(scans_[i], scans_[j])) {
          near.emplace_back(distance, j);
        }
      }
      std::sort(near.begin(), near.end());
      if (near.size() > graph_.max_pairs_per_scan) near.resize(graph_.max_pairs_per_scan);
      for (const auto& [d, j] : near) partners[j - first].push_back(i);
    }
    ScanMatchParams match = config_.scan_match.match;
    match.min_correction_sigmas = 0.0;  // a pair that agrees (no correction) says so too
    // A measurement of the two scans' difference: the graph adds the prior itself.
    match.peak_with_prior = false;
    std::vector<Pair> pairs;
    for (std::size_t j = first; j < last; ++j) {
      if (partners[j - first].empty()) continue;
      OctreeMap map = map_of(scans_[j]);
      const MapSnapshot snapshot = map.snapshot();
      for (const std::size_t i : partners[j - first]) {
        ++report.pairs_tried;
        const Scan& a = scans_[i];
        const Scan& b = scans_[j];
        // The prior on the difference of the two scans' errors, from the Gauss–Markov process.
        const double rho = std::exp(-std::abs(a.t_s - b.t_s) / config_.horizontal_tau_s);
        const double var = std::max(1e-4, a.sigma_m * a.sigma_m + b.sigma_m * b.sigma_m -
                                              2.0 * rho * a.sigma_m * b.sigma_m);
        const ScanMatchPrior prior{var, 0.0, var, 0.0};
        const ScanMatchResult r = match_scan(a.points, a.pivot, prior, snapshot, match);
        if (r.status != ScanMatchStatus::matched) continue;
        // A spread of zero would be infinite information: not a measurement to trust.
        if (!(r.sigma_sharp_m > 0.0) || (r.constrained_axes == 2 && !(r.sigma_flat_m > 0.0))) {
          continue;
        }
        ++report.pairs_matched;
        if (r.constrained_axes == 1) ++report.pairs_one_direction;
        Pair p;
        p.earlier = j;
        p.later = i;
        p.cx = r.dx;
        p.cy = r.dy;
        const Vec3 f = r.flat_axis;
        const Vec3 s{-f.y, f.x, 0.0};
        const double is = 1.0 / (r.sigma_sharp_m * r.sigma_sharp_m);
        p.ixx = is * s.x * s.x;
        p.ixy = is * s.x * s.y;
        p.iyy = is * s.y * s.y;
        if (r.constrained_axes == 2) {
          const double iflat = 1.0 / (r.sigma_flat_m * r.sigma_flat_m);
          p.ixx += iflat * f.x * f.x;
          p.ixy += iflat * f.x * f.y;
          p.iyy += iflat * f.y * f.y;
        }
        p.constrained_axes = r.constrained_axes;
        pairs.push_back(p);
      }
    }
    return pairs;
  }

  void solve_block(std::size_t first, std::size_t last, std::vector<Pair>& pairs,
                   std::vector<Vec3>& corrections, ScanGraphReport& report) const {
    const std::size_t n = 2 * (last - first);
    std::vector<double> h, g, solved(n, 0.0);
    const auto at = [&](std::size_t scan, int axis) {
      return 2 * (scan - first) + static_cast<std::size_t>(axis);
    };
    for (int iteration = 0; iteration <= graph_.robust_iterations; ++iteration) {
      h.assign(n * n, 0.0);
      g.assign(n, 0.0);
      const auto add = [&](std::size_t r, std::size_t c, double v) { h[r * n + c] += v; };
      // The prior: the first scan's error about zero, then each scan's given the one before.
      for (int axis = 0; axis < 2; ++axis) {
        const double s0 = scans_[first].sigma_m;
        add(at(first, axis), at(first, axis), 1.0 / (s0 * s0));
        for (std::size_t k = first + 1; k < last; ++k) {
          const double a =
              std::exp(-(scans_[k].t_s - scans_[k - 1].t_s) / config_.horizontal_tau_s);
          // The step's variance keeps each scan's own sigma as its error's spread: where the
          // estimator's sigma grew (a transit away from the tether's base) the error may have
          // changed by that much.
          const double sk = scans_[k].sigma_m, sp = scans_[k - 1].sigma_m;
          const double q =
              1.0 / std::max({1e-8, sk * sk - a * a * sp * sp, (1.0 - a * a) * sk * sk});
          const std::size_t u = at(k, axis), v = at(k - 1, axis);
          add(u, u, q);
          add(v, v, a * a * q);
          add(u, v, -a * q);
          add(v, u, -a * q);
        }
      }
      for (const Pair& p : pairs) {
        const double info[2][2] = {{p.ixx, p.ixy}, {p.ixy, p.iyy}};
        const double c[2] = {p.cx, p.cy};
        for (int r = 0; r < 2; ++r) {
          for (int k = 0; k < 2; ++k) {
            const double v = p.weight * info[r][k];
            add(at(p.later, r), at(p.later, k), v);
            add(at(p.earlier, r), at(p.earlier, k), v);
            add(at(p.later, r), at(p.earlier, k), -v);
            add(at(p.earlier, r), at(p.later, k), -v);
            g[at(p.later, r)] += v * c[k];
            g[at(p.earlier, r)] -= v * c[k];
          }
        }
      }
      if (!solve_spd(h, g, n)) {
        // Only a pair's information that is not finite can do this (the prior alone is
        // definite): the last solution stands, or none.
        ++report.failed_solves;
        g = solved;
        break;
      }
      solved = g;
      if (iteration == graph_.robust_iterations) break;
      // Each pair's weight from its disagreement with the solution: a Cauchy kernel in the
      // match's own sigmas.
      const double k2 = graph_.robust_sigmas * graph_.robust_sigmas;
      for (Pair& p : pairs) {
        const double ex = g[at(p.later, 0)] - g[at(p.earlier, 0)] - p.cx;
        const double ey = g[at(p.later, 1)] - g[at(p.earlier, 1)] - p.cy;
        const double m2 = ex * (p.ixx * ex + p.ixy * ey) + ey * (p.ixy * ex + p.iyy * ey);
        p.weight = 1.0 / (1.0 + m2 / k2);
      }
    }
    for (std::size_t k = first; k < last; ++k) {
      corrections[k] = {g[at(k, 0)], g[at(k, 1)], 0.0};
    }
    for (const Pair& p : pairs) {
      report.pairs_down_weighted += p.weight < 0.5 ? 1U : 0U;
      report.edges.push_back({p.earlier, p.later, p.cx, p.cy, p.constrained_axes, p.weight});
    }
  }

  // Each ping's offset: its scan's correction and its shift onto the scan's line; between
  // scans, the corrections interpolated in time.
  std::vector<PoseOffset> per_ping(const std::vector<Vec3>& corrections) const {
    std::vector<PoseOffset> out(rays_.size());
    if (scans_.empty()) return out;
    std::size_t next = 0;  // the first scan that ends after the ping
    for (std::size_t i = 0; i < rays_.size(); ++i) {
      while (next < scans_.size() && scans_[next].end <= i) ++next;
      if (next < scans_.size() && scans_[next].begin <= i) {
        out[i].shift = corrections[next] + scans_[next].motion[i - scans_[next].begin];
        continue;
      }
      const double t = seconds(states_[i].t_ns);
      if (next == 0) {
        out[i].shift = corrections.front();
      } else if (next == scans_.size()) {
        out[i].shift = corrections.back();
      } else {
        const Scan& a = scans_[next - 1];
        const Scan& b = scans_[next];
        const double f = std::clamp((t - a.t_s) / std::max(1e-9, b.t_s - a.t_s), 0.0, 1.0);
        out[i].shift = corrections[next - 1] * (1.0 - f) + corrections[next] * f;
      }
    }
    return out;
  }

  const std::vector<PlacedRay>& rays_;
  const std::vector<pose::RovState>& states_;
  const LocaliseConfig& config_;
  const ScanGraphConfig& graph_;
  const MapParams& map_params_;
  std::vector<double> returns_;  // each ping's first return (NaN: none)
  std::vector<Scan> scans_;
};

}  // namespace

std::vector<PoseOffset> solve_scan_graph(const std::vector<PlacedRay>& rays,
                                         const std::vector<pose::RovState>& states,
                                         const LocaliseConfig& config, const MapParams& map_params,
                                         ScanGraphReport* report) {
  ScanGraphReport local;
  if (rays.size() != states.size()) return std::vector<PoseOffset>(rays.size());
  GraphBuilder builder(rays, states, config, map_params);
  std::vector<PoseOffset> out = builder.solve(report != nullptr ? *report : local);
  return out;
}

}  // namespace cavemap::mapping::localise
