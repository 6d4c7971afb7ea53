#include "cavemap/sim/world/cave_world.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <numbers>

#include "angles.hpp"
#include "cavemap/sim/world/random.hpp"
#include "sdf_shapes.hpp"

namespace cavemap::sim::world {
namespace {

constexpr double kCliffTop = 30.0;  // the cliff's top: far above anything the sonar sees
constexpr double kSeaFar = 1000.0;  // the sea polygon's far edge
constexpr double kFloorVee = 0.3;   // the floor's centre is this much below its edges
// Roughness octaves: wavelengths (m) and weights (they add up to 1, so |displacement| <= a).
constexpr double kRoughWave1 = 4.0, kRoughWeight1 = 0.75;
constexpr double kRoughWave2 = 1.0, kRoughWeight2 = 0.25;
// How far the smooth canyon's distance can stretch: the bend squeezes distances along the
// centre line by up to 1 / (1 - |u| / R) (|u| <= 10 m, R ~ 70 m: 1.17), the taper adds a few
// per cent. The tracer divides by this.
constexpr double kSmoothLipschitz = 1.25;

Vec3 dir_of(double heading_rad) {
  return {std::sin(heading_rad), std::cos(heading_rad), 0.0};
}
Vec3 right_of(double heading_rad) {
  return {std::cos(heading_rad), -std::sin(heading_rad), 0.0};
}
double dot2(Vec3 a, Vec3 b) {
  return a.x * b.x + a.y * b.y;
}
double wrap_pi(double a) {
  return std::remainder(a, 2.0 * kPi);
}

}  // namespace

CaveWorld::CaveWorld(CaveOptions options)
    : options_(options),
      rough1_(stream_key(options.seed, Stream::roughness)),
      rough2_(hash_combine(stream_key(options.seed, Stream::roughness), 2)) {
  const CaveOptions& o = options_;
  const double h0 = o.mouth_heading_deg * kPi / 180.0;
  bend_rad_ = std::abs(o.bend_deg) * kPi / 180.0;
  sign_ = o.bend_deg >= 0.0 ? 1.0 : -1.0;
  radius_m_ = bend_rad_ > 1e-9 ? o.bend_length_m / bend_rad_ : 1e12;
  arc_start_ = dir_of(h0) * o.straight_m;
  arc_centre_ = arc_start_ + right_of(h0) * (sign_ * radius_m_);
  arc_end_ = arc_centre_ - right_of(h0 + sign_ * bend_rad_) * (sign_ * radius_m_);
  mouth_dir_ = dir_of(h0);
  mouth_right_ = right_of(h0);
  end_dir_ = dir_of(h0 + sign_ * bend_rad_);
  end_right_ = right_of(h0 + sign_ * bend_rad_);

  // The roughness's slope bound: each octave's value noise changes by at most kMaxSlope per
  // wavelength along an axis, so the gradient is at most sqrt(3) times the sum.
  const double per_axis = o.roughness_m * ValueNoise::kMaxSlope *
                          (kRoughWeight1 / kRoughWave1 + kRoughWeight2 / kRoughWave2);
  smooth_lipschitz_ = kSmoothLipschitz;
  lipschitz_ = kSmoothLipschitz + std::sqrt(3.0) * per_axis;

  place_rubble();

  // The truth's box: the cave from sea_margin outside the mouth to the back, its full width.
  const double reach = o.half_width_surface_m * (1.0 + o.asymmetry) + 4.0;
  Vec3 lo{1e9, 1e9, 0.0}, hi{-1e9, -1e9, 0.0};
  for (double s = -o.sea_margin_m; s <= o.length_m + 1.0; s += 0.5) {
    const CaveStation st = at(s);
    for (const double side : {-reach, reach}) {
      const Vec3 q = st.centre + right_of(st.heading_deg * kPi / 180.0) * side;
      lo.x = std::min(lo.x, q.x), lo.y = std::min(lo.y, q.y);
      hi.x = std::max(hi.x, q.x), hi.y = std::max(hi.y, q.y);
    }
  }
  const double deepest = std::max({o.depth_mouth_m + kFloorVee, o.depth_end_m + kFloorVee,
                                   o.seabed_depth_m + o.seabed_slope * o.sea_margin_m});
  lo.z = -deepest - o.roughness_m - 1.0;
  bounds_ = {lo, hi};
}

CaveStation CaveWorld::at(double s) const {
  const CaveOptions& o = options_;
  const double h0 = o.mouth_heading_deg * kPi / 180.0;
  double h = h0;
  Vec3 c;
  if (s <= o.straight_m) {
    c = dir_of(h0) * s;
  } else if (s <= o.straight_m + o.bend_length_m) {
    h = h0 + sign_ * (s - o.straight_m) / radius_m_;
    c = arc_centre_ - right_of(h) * (sign_ * radius_m_);
  } else {
    h = h0 + sign_ * bend_rad_;
    c = arc_end_ + dir_of(h) * (s - o.straight_m - o.bend_length_m);
  }
  return {s, 0.0, c, dir_of(h), h * 180.0 / kPi};
}

CaveStation CaveWorld::locate(Vec3 p) const {
  const CaveOptions& o = options_;
  const double h0 = o.mouth_heading_deg * kPi / 180.0;
  const Vec3 flat{p.x, p.y, 0.0};
  CaveStation best;
  double best_d2 = std::numeric_limits<double>::infinity();
  const auto consider = [&](double s, Vec3 c, double h) {
    const Vec3 v = flat - c;
    const double d2 = dot2(v, v);
    if (d2 < best_d2) {
      best_d2 = d2;
      best = {s, dot2(v, right_of(h)), c, dir_of(h), h * 180.0 / kPi};
    }
  };
  // The first straight, extended out to sea.
  const double s1 = std::min(dot2(flat, dir_of(h0)), o.straight_m);
  consider(s1, dir_of(h0) * s1, h0);
  // The bend.
  if (bend_rad_ > 1e-9) {
    const Vec3 v = flat - arc_centre_;
    const double h = std::atan2(sign_ * v.y, -sign_ * v.x);
    const double tau = std::clamp(sign_ * wrap_pi(h - h0) * radius_m_, 0.0, o.bend_length_m);
    const double hc = h0 + sign_ * tau / radius_m_;
    consider(o.straight_m + tau, arc_centre_ - right_of(hc) * (sign_ * radius_m_), hc);
  }
  // The last straight, extended into the rock.
  const double he = h0 + sign_ * bend_rad_;
  const double s3 = std::max(dot2(flat - arc_end_, dir_of(he)), 0.0);
  consider(o.straight_m + o.bend_length_m + s3, arc_end_ + dir_of(he) * s3, he);
  return best;
}

// locate()'s s and u without its trigonometry (the distance functions' hot path): the same
// three candidates, with the directions of the straights computed once and the bend's from the
// point's own radius vector. On the bend (unclamped) the centre-line point is the arc's point on
// that radius, and its heading is the radius's; the arc parameter is the clockwise angle from the
// bend's first radius to it.
CaveWorld::Along CaveWorld::along(Vec3 p) const {
  const CaveOptions& o = options_;
  const Vec3 flat{p.x, p.y, 0.0};
  Along best{0.0, 0.0};
  double best_d2 = std::numeric_limits<double>::infinity();
  const auto consider = [&](double s, Vec3 c, Vec3 right) {
    const Vec3 v = flat - c;
    const double d2 = dot2(v, v);
    if (d2 < best_d2) {
      best_d2 = d2;
      best = {s, dot2(v, right)};
    }
  };
  const double s1 = std::min(dot2(flat, mouth_dir_), o.straight_m);
  consider(s1, mouth_dir_ * s1, mouth_right_);
  if (bend_rad_ > 1e-9) {
    const Vec3 v = flat - arc_centre_;
    const double r = std::sqrt(dot2(v, v));
    const Vec3 w0 = (arc_start_ - arc_centre_) * (1.0 / radius_m_);
    const double angle = std::atan2(-(w0.x * v.y - w0.y * v.x), dot2(w0, v));
    const double tau = std::clamp(sign_ * angle * radius_m_, 0.0, o.bend_length_m);
    if (tau <= 0.0) {
      consider(o.straight_m, arc_start_, mouth_right_);
    } else if (tau >= o.bend_length_m) {
      consider(o.straight_m + o.bend_length_m, arc_end_, end_right_);
    } else if (r > 0.0) {
      const Vec3 radial = v * (1.0 / r);
      consider(o.straight_m + tau, arc_centre_ + radial * radius_m_, radial * -sign_);
    }
  }
  const double s3 = std::max(dot2(flat - arc_end_, end_dir_), 0.0);
  consider(o.straight_m + o.bend_length_m + s3, arc_end_ + end_dir_ * s3, end_right_);
  return best;
}

double CaveWorld::floor_z(double s, double u) const {
  const CaveOptions& o = options_;
  const double f = std::clamp(s / o.length_m, 0.0, 1.0);
  const double depth = o.depth_mouth_m + (o.depth_end_m - o.depth_mouth_m) * f;
  const double taper =
      s <= o.taper_start_m
          ? 1.0
          : 1.0 - (1.0 - o.end_taper) *
                      std::clamp((s - o.taper_start_m) / (o.length_m - o.taper_start_m), 0.0, 1.0);
  const double half = o.half_width_floor_m * taper * (1.0 + (u >= 0.0 ? 1.0 : -1.0) * o.asymmetry);
  return -depth - kFloorVee * (1.0 - std::min(std::abs(u) / half, 1.0));
}

double CaveWorld::half_width(double s, double z, double u_sign) const {
  // The polygon's edge at height z, found by the section distance's zero crossing.
  double lo = 0.0, hi = 50.0;
  for (int i = 0; i < 60; ++i) {
    const double mid = (lo + hi) / 2.0;
    (section_distance(s, u_sign * mid, z) < 0.0 ? lo : hi) = mid;
  }
  return lo;
}

double CaveWorld::section_distance(double s, double u, double z) const {
  const CaveOptions& o = options_;
  const double f = std::clamp(s / o.length_m, 0.0, 1.0);
  const double depth = o.depth_mouth_m + (o.depth_end_m - o.depth_mouth_m) * f;
  const double taper =
      s <= o.taper_start_m
          ? 1.0
          : 1.0 - (1.0 - o.end_taper) *
                      std::clamp((s - o.taper_start_m) / (o.length_m - o.taper_start_m), 0.0, 1.0);
  const double r = taper * (1.0 + o.asymmetry), l = taper * (1.0 - o.asymmetry);
  const double z_floor = -depth;
  const double z_lower = -depth * 2.0 / 3.0;  // "about one third of the way to the surface"
  const double z_ledge = z_lower + o.ledge_rise_m;
  const double top_out = 1.5;  // the cliff above water leans back a little
  const std::array<sdf::Vec2, 11> section{{
      {r * o.half_width_floor_m, z_floor},
      {r * o.half_width_lower_top_m, z_lower},
      {r * o.half_width_shoulder_m, z_ledge},
      {r * o.half_width_surface_m, 0.0},
      {r * (o.half_width_surface_m + top_out), kCliffTop},
      {-l * (o.half_width_surface_m + top_out), kCliffTop},
      {-l * o.half_width_surface_m, 0.0},
      {-l * o.half_width_shoulder_m, z_ledge},
      {-l * o.half_width_lower_top_m, z_lower},
      {-l * o.half_width_floor_m, z_floor},
      {0.0, z_floor - kFloorVee},
  }};
  return sdf::polygon({u, z}, section);
}

double CaveWorld::roughness(Vec3 p) const {
  return options_.roughness_m *
         (kRoughWeight1 * rough1_(p.x / kRoughWave1, p.y / kRoughWave1, p.z / kRoughWave1) +
          kRoughWeight2 * rough2_(p.x / kRoughWave2, p.y / kRoughWave2, p.z / kRoughWave2));
}

CaveWorld::Parts CaveWorld::parts(Vec3 p, bool with_rocks) const {
  const CaveOptions& o = options_;
  const Along st = along(p);
  Parts out{};
  out.canyon_smooth = -sdf::product(section_distance(st.s, st.u, p.z), st.s - o.length_m);
  out.canyon = out.canyon_smooth + (o.roughness_m > 0.0 ? roughness(p) : 0.0);
  // The sea: out from the cliff line (o >= 0) and above the seabed.
  const double out_m = -dot2(p, mouth_dir_);
  const std::array<sdf::Vec2, 4> sea{{{0.0, kCliffTop},
                                      {0.0, -o.seabed_depth_m},
                                      {kSeaFar, -o.seabed_depth_m - o.seabed_slope * kSeaFar},
                                      {kSeaFar, kCliffTop}}};
  out.sea = -sdf::polygon({out_m, p.z}, sea);
  const double walls = std::max(out.canyon, out.sea);
  out.rocks = with_rocks ? rock_distance(p, walls) : std::numeric_limits<double>::infinity();
  return out;
}

double CaveWorld::wall_signed_distance(Vec3 p) const {
  const Parts q = parts(p, true);
  return std::min(std::max(q.canyon, q.sea), q.rocks);
}

double CaveWorld::trace_distance(Vec3 p) const {
  const CaveOptions& o = options_;
  const Along st = along(p);
  const double smooth = -sdf::product(section_distance(st.s, st.u, p.z), st.s - o.length_m);
  // Far from the walls the roughness cannot reach: step by the smooth distance less its
  // amplitude. Near them, by the rough distance over the rough surface's slope bound.
  const double canyon = smooth > 2.0 * o.roughness_m ? (smooth - o.roughness_m) / smooth_lipschitz_
                                                     : (smooth + roughness(p)) / lipschitz_;
  const std::array<sdf::Vec2, 4> sea{{{0.0, kCliffTop},
                                      {0.0, -o.seabed_depth_m},
                                      {kSeaFar, -o.seabed_depth_m - o.seabed_slope * kSeaFar},
                                      {kSeaFar, kCliffTop}}};
  const double sea_d = -sdf::polygon({-dot2(p, mouth_dir_), p.z}, sea);
  const double walls = std::max(canyon, sea_d);
  return std::min({walls, rock_distance(p, walls), -p.z});
}

Material CaveWorld::wall_material_at(Vec3 p) const {
  const Parts q = parts(p, true);
  if (q.rocks < std::max(q.canyon, q.sea)) return Material::rubble;
  if (q.canyon >= q.sea) return Material::rock;
  // Outside the mouth: the seabed or the cliff face, whichever is nearer.
  const CaveOptions& o = options_;
  const double out_m = -dot2(p, mouth_dir_);
  const double bed = (p.z + o.seabed_depth_m + o.seabed_slope * out_m) /
                     std::sqrt(1.0 + o.seabed_slope * o.seabed_slope);
  return bed < out_m ? Material::sand : Material::rock;
}

bool CaveWorld::in_truth_region(Vec3 p) const {
  if (!bounds_.contains(p)) return false;
  const Along st = along(p);
  const CaveOptions& o = options_;
  if (st.s < -o.sea_margin_m || st.s > o.length_m + 1.0) return false;
  return std::abs(st.u) <= o.half_width_surface_m * (1.0 + o.asymmetry) + 3.0;
}

void CaveWorld::place_rubble() {
  const CaveOptions& o = options_;
  rubble_.clear();
  // The floor's area, from its width along the cave.
  double area = 0.0;
  constexpr double ds = 0.5;
  // floor_z far from the centre is the floor's edge, above the vee.
  const auto floor_edge = [this](double s) { return floor_z(s, 1e3) + 0.05; };
  for (double s = ds / 2.0; s < o.length_m; s += ds) {
    area += ds * (half_width(s, floor_edge(s), 1.0) + half_width(s, floor_edge(s), -1.0));
  }
  const auto count = static_cast<std::size_t>(std::lround(o.rubble_per_m2 * area));
  const std::uint64_t key = stream_key(o.seed, Stream::rubble);
  double min_x = 1e9, min_y = 1e9, max_x = -1e9, max_y = -1e9;
  for (std::size_t i = 0; i < count; ++i) {
    const std::uint64_t k = hash_combine(key, i);
    const auto u = [k](std::uint64_t j) { return unit01(hash_combine(k, j)); };
    const double s = 0.5 + u(0) * (o.length_m - 1.0);
    const double floor_mid = floor_edge(s);
    const double across = -half_width(s, floor_mid, -1.0) +
                          u(1) * (half_width(s, floor_mid, 1.0) + half_width(s, floor_mid, -1.0));
    const double size =
        o.rubble_min_half_m + (o.rubble_max_half_m - o.rubble_min_half_m) * u(2) * u(2);
    RubbleBlock b{};
    b.half_extent = {size * (0.7 + 0.6 * u(3)), size * (0.7 + 0.6 * u(4)),
                     size * (0.45 + 0.4 * u(5))};
    b.rounding_m = 0.25 * std::min({b.half_extent.x, b.half_extent.y, b.half_extent.z});
    b.bounding_radius_m = mapping::norm(b.half_extent);
    const CaveStation st = at(s);
    const Vec3 c = st.centre + right_of(st.heading_deg * kPi / 180.0) * (0.9 * across);
    // Partly buried: the block's centre sits between 0.2 and 0.6 of its half-height above the
    // floor.
    b.centre = {c.x, c.y, floor_z(s, 0.9 * across) + b.half_extent.z * (0.2 + 0.4 * u(6))};
    const double yaw = 2.0 * kPi * u(7);
    const double tilt = (u(8) - 0.5) * (50.0 * kPi / 180.0);
    // Block -> world is Rz(yaw) Rx(tilt); store its transpose.
    const double cy = std::cos(yaw), sy = std::sin(yaw), ct = std::cos(tilt), st_ = std::sin(tilt);
    const double m[3][3] = {{cy, -sy * ct, sy * st_}, {sy, cy * ct, -cy * st_}, {0.0, st_, ct}};
    for (int r = 0; r < 3; ++r)
      for (int col = 0; col < 3; ++col) b.rot[r][col] = m[col][r];
    rubble_.push_back(b);
    rubble_top_z_ = std::max(rubble_top_z_, b.centre.z + b.bounding_radius_m);
    min_x = std::min(min_x, b.centre.x - b.bounding_radius_m);
    min_y = std::min(min_y, b.centre.y - b.bounding_radius_m);
    max_x = std::max(max_x, b.centre.x + b.bounding_radius_m);
    max_y = std::max(max_y, b.centre.y + b.bounding_radius_m);
  }
  grid_.clear();
  grid_nx_ = grid_ny_ = 0;
  if (rubble_.empty()) return;
  grid_x0_ = min_x;
  grid_y0_ = min_y;
  grid_nx_ = static_cast<long>(std::ceil((max_x - min_x) / grid_cell_m_)) + 1;
  grid_ny_ = static_cast<long>(std::ceil((max_y - min_y) / grid_cell_m_)) + 1;
  grid_.assign(static_cast<std::size_t>(grid_nx_ * grid_ny_), {});
  for (std::size_t i = 0; i < rubble_.size(); ++i) {
    const RubbleBlock& b = rubble_[i];
    const auto cell = [this](double v, double v0) {
      return static_cast<long>(std::floor((v - v0) / grid_cell_m_));
    };
    const long i0 = cell(b.centre.x - b.bounding_radius_m, grid_x0_);
    const long i1 = cell(b.centre.x + b.bounding_radius_m, grid_x0_);
    const long j0 = cell(b.centre.y - b.bounding_radius_m, grid_y0_);
    const long j1 = cell(b.centre.y + b.bounding_radius_m, grid_y0_);
    for (long j = std::max(j0, 0L); j <= std::min(j1, grid_ny_ - 1); ++j)
      for (long ii = std::max(i0, 0L); ii <= std::min(i1, grid_nx_ - 1); ++ii)
        grid_[static_cast<std::size_t>(j * grid_nx_ + ii)].push_back(static_cast<std::uint32_t>(i));
  }
}

double CaveWorld::rock_distance(Vec3 p, double no_need_beyond) const {
  if (rubble_.empty()) return std::numeric_limits<double>::infinity();
  // Lower bounds for every block: the height above the highest one, the distance to the grid.
  const double gx1 = grid_x0_ + static_cast<double>(grid_nx_) * grid_cell_m_;
  const double gy1 = grid_y0_ + static_cast<double>(grid_ny_) * grid_cell_m_;
  const double dx = std::max({grid_x0_ - p.x, p.x - gx1, 0.0});
  const double dy = std::max({grid_y0_ - p.y, p.y - gy1, 0.0});
  const double far = std::max(std::hypot(dx, dy), p.z - rubble_top_z_);
  if (far >= no_need_beyond) return far;
  // The blocks registered in the 3 x 3 cells around p; any other block lies wholly outside
  // those cells, at least as far as their boundary.
  const double fx = (p.x - grid_x0_) / grid_cell_m_, fy = (p.y - grid_y0_) / grid_cell_m_;
  const long ci = static_cast<long>(std::floor(fx)), cj = static_cast<long>(std::floor(fy));
  const double in_x = fx - std::floor(fx), in_y = fy - std::floor(fy);
  const double block_bound = grid_cell_m_ * (1.0 + std::min({in_x, 1.0 - in_x, in_y, 1.0 - in_y}));
  double best = std::numeric_limits<double>::infinity();
  for (long j = cj - 1; j <= cj + 1; ++j) {
    if (j < 0 || j >= grid_ny_) continue;
    for (long i = ci - 1; i <= ci + 1; ++i) {
      if (i < 0 || i >= grid_nx_) continue;
      for (const std::uint32_t idx : grid_[static_cast<std::size_t>(j * grid_nx_ + i)]) {
        const RubbleBlock& b = rubble_[idx];
        const Vec3 d = p - b.centre;
        if (mapping::norm(d) - b.bounding_radius_m >= best) continue;
        const Vec3 q{b.rot[0][0] * d.x + b.rot[0][1] * d.y + b.rot[0][2] * d.z,
                     b.rot[1][0] * d.x + b.rot[1][1] * d.y + b.rot[1][2] * d.z,
                     b.rot[2][0] * d.x + b.rot[2][1] * d.y + b.rot[2][2] * d.z};
        best = std::min(best, sdf::round_box(q, b.half_extent, b.rounding_m));
      }
    }
  }
  return std::max(far, std::min(best, block_bound));
}

}  // namespace cavemap::sim::world
