#include "cavemap/mapping/localise/scan_match.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "cavemap/mapping/cell_key.hpp"
#include "cavemap/mapping/localise/pose_offset.hpp"

namespace cavemap::mapping::localise {
namespace {

// The exact squared Euclidean distance transform along one line (Felzenszwalb and Huttenlocher,
// "Distance transforms of sampled functions", 2012): f holds 0 at surfaces and a large value
// elsewhere on entry, the squared distance (in cells²) to the nearest surface on return.
void distance_1d(float* f, std::size_t n, std::size_t stride, std::vector<float>& line,
                 std::vector<int>& v, std::vector<float>& z) {
  line.resize(n);
  v.resize(n);
  z.resize(n + 1);
  for (std::size_t i = 0; i < n; ++i) line[i] = f[i * stride];
  constexpr float kInf = std::numeric_limits<float>::infinity();
  int k = 0;
  v[0] = 0;
  z[0] = -kInf;
  z[1] = kInf;
  for (int q = 1; q < static_cast<int>(n); ++q) {
    float s = 0.0F;
    for (;;) {
      const int p = v[static_cast<std::size_t>(k)];
      s = ((line[static_cast<std::size_t>(q)] + static_cast<float>(q * q)) -
           (line[static_cast<std::size_t>(p)] + static_cast<float>(p * p))) /
          static_cast<float>(2 * (q - p));
      if (s <= z[static_cast<std::size_t>(k)] && k > 0) {
        --k;
      } else {
        break;
      }
    }
    if (s <= z[static_cast<std::size_t>(k)]) {  // k == 0: q replaces the first parabola
      v[0] = q;
      z[1] = kInf;
      continue;
    }
    ++k;
    v[static_cast<std::size_t>(k)] = q;
    z[static_cast<std::size_t>(k)] = s;
    z[static_cast<std::size_t>(k) + 1] = kInf;
  }
  k = 0;
  for (int q = 0; q < static_cast<int>(n); ++q) {
    while (z[static_cast<std::size_t>(k) + 1] < static_cast<float>(q)) ++k;
    const int p = v[static_cast<std::size_t>(k)];
    f[static_cast<std::size_t>(q) * stride] =
        static_cast<float>((q - p) * (q - p)) + line[static_cast<std::size_t>(p)];
  }
}

// The map's surfaces around the scan as a field of per-point log-likelihoods.
class LikelihoodField {
 public:
  bool build(const MapSnapshot& map, Vec3 lo, Vec3 hi, const ScanMatchParams& p) {
    res_ = map.resolution();
    const auto klo = cell_of(lo, res_);
    const auto khi = cell_of(hi, res_);
    if (!klo || !khi) return false;
    origin_ = *klo;
    nx_ = static_cast<std::size_t>(khi->x - klo->x + 1);
    ny_ = static_cast<std::size_t>(khi->y - klo->y + 1);
    nz_ = static_cast<std::size_t>(khi->z - klo->z + 1);
    if (nx_ * ny_ * nz_ > p.max_field_cells) return false;
    constexpr float kFar = 1e9F;
    cells_.assign(nx_ * ny_ * nz_, kFar);
    // A probability that rounds onto 128 would make every unknown cell a surface.
    const std::uint8_t occupied =
        std::max<std::uint8_t>(map.scale().value_for(p.occupied_p), kUnknownCell + 1);
    using G = MapSnapshot::Geometry;
    const BrickKey blo = G::brick_of(*klo), bhi = G::brick_of(*khi);
    map.for_each_brick_in(blo, bhi, [&](const BrickView<MapSnapshot::kBrickLog2>& b) {
      for (int i = 0; i < G::kCells; ++i) {
        if (b.cells[i] < occupied) continue;
        const CellKey c = G::cell_at(b.key, i);
        const std::int64_t x = c.x - origin_.x, y = c.y - origin_.y, z = c.z - origin_.z;
        if (x < 0 || y < 0 || z < 0 || x >= static_cast<std::int64_t>(nx_) ||
            y >= static_cast<std::int64_t>(ny_) || z >= static_cast<std::int64_t>(nz_)) {
          continue;
        }
        cells_[index(static_cast<std::size_t>(x), static_cast<std::size_t>(y),
                     static_cast<std::size_t>(z))] = 0.0F;
        ++surfaces_;
      }
    });
    if (surfaces_ == 0) return true;
    std::vector<float> line, z;
    std::vector<int> v;
    for (std::size_t k = 0; k < nz_; ++k) {
      for (std::size_t j = 0; j < ny_; ++j) {
        distance_1d(&cells_[index(0, j, k)], nx_, 1, line, v, z);
      }
    }
    for (std::size_t k = 0; k < nz_; ++k) {
      for (std::size_t i = 0; i < nx_; ++i) {
        distance_1d(&cells_[index(i, 0, k)], ny_, nx_, line, v, z);
      }
    }
    for (std::size_t j = 0; j < ny_; ++j) {
      for (std::size_t i = 0; i < nx_; ++i) {
        distance_1d(&cells_[index(i, j, 0)], nz_, nx_ * ny_, line, v, z);
      }
    }
    // Squared distance (cells²) to the log-likelihood of a return there.
    const double s2 = 2.0 * (p.point_sigma_m / res_) * (p.point_sigma_m / res_);
    const double eps = p.outlier_weight;
    floor_ = static_cast<float>(std::log(eps));
    near_threshold_ = static_cast<float>(std::log(eps + (1.0 - eps) * std::exp(-2.0)));
    for (float& c : cells_) {
      c = static_cast<float>(std::log(eps + (1.0 - eps) * std::exp(-static_cast<double>(c) / s2)));
    }
    return true;
  }

  [[nodiscard]] std::size_t surfaces() const { return surfaces_; }
  [[nodiscard]] float floor() const { return floor_; }
  [[nodiscard]] float near_threshold() const { return near_threshold_; }
  [[nodiscard]] std::size_t nx() const { return nx_; }
  [[nodiscard]] std::size_t ny() const { return ny_; }
  [[nodiscard]] std::size_t nz() const { return nz_; }
  [[nodiscard]] const float* data() const { return cells_.data(); }

  // The point in cell units from the field's origin (cell centres at integers).
  [[nodiscard]] Vec3 to_cells(Vec3 q) const {
    return {q.x / res_ - static_cast<double>(origin_.x) - 0.5,
            q.y / res_ - static_cast<double>(origin_.y) - 0.5,
            q.z / res_ - static_cast<double>(origin_.z) - 0.5};
  }
  // Trilinear interpolation; the floor outside.
  [[nodiscard]] double at(Vec3 c) const {
    const double fx = std::floor(c.x), fy = std::floor(c.y), fz = std::floor(c.z);
    if (fx < 0 || fy < 0 || fz < 0 || fx + 1 >= static_cast<double>(nx_) ||
        fy + 1 >= static_cast<double>(ny_) || fz + 1 >= static_cast<double>(nz_)) {
      return nearest(c);  // the edge: the field is at the floor there anyway
    }
    const auto i = static_cast<std::size_t>(fx), j = static_cast<std::size_t>(fy),
               k = static_cast<std::size_t>(fz);
    const double ax = c.x - fx, ay = c.y - fy, az = c.z - fz;
    const auto v = [&](std::size_t di, std::size_t dj, std::size_t dk) {
      return static_cast<double>(cells_[index(i + di, j + dj, k + dk)]);
    };
    const double c00 = v(0, 0, 0) * (1 - ax) + v(1, 0, 0) * ax;
    const double c10 = v(0, 1, 0) * (1 - ax) + v(1, 1, 0) * ax;
    const double c01 = v(0, 0, 1) * (1 - ax) + v(1, 0, 1) * ax;
    const double c11 = v(0, 1, 1) * (1 - ax) + v(1, 1, 1) * ax;
    return (c00 * (1 - ay) + c10 * ay) * (1 - az) + (c01 * (1 - ay) + c11 * ay) * az;
  }
  [[nodiscard]] double nearest(Vec3 c) const {
    const double x = std::round(c.x), y = std::round(c.y), z = std::round(c.z);
    if (x < 0 || y < 0 || z < 0 || x >= static_cast<double>(nx_) || y >= static_cast<double>(ny_) ||
        z >= static_cast<double>(nz_)) {
      return static_cast<double>(floor_);
    }
    return static_cast<double>(cells_[index(
        static_cast<std::size_t>(x), static_cast<std::size_t>(y), static_cast<std::size_t>(z))]);
  }

 private:
  [[nodiscard]] std::size_t index(std::size_t i, std::size_t j, std::size_t k) const {
    return (k * ny_ + j) * nx_ + i;
  }
  double res_ = 0.1;
  CellKey origin_;
  std::size_t nx_ = 0, ny_ = 0, nz_ = 0;
  std::vector<float> cells_;
  std::size_t surfaces_ = 0;
  float floor_ = 0.0F, near_threshold_ = 0.0F;  // near: within 2 σ of a surface
};

// The 2×2 symmetric matrix's eigenvalues (ascending) and the unit eigenvector of the larger.
struct Eigen2 {
  double small, large;
  Vec3 large_axis;
};
Eigen2 eigen2(double xx, double xy, double yy) {
  const double m = 0.5 * (xx + yy);
  const double d = std::sqrt(std::max(0.0, 0.25 * (xx - yy) * (xx - yy) + xy * xy));
  Eigen2 e{m - d, m + d, {1.0, 0.0, 0.0}};
  if (std::abs(xy) > 1e-15) {
    e.large_axis = normalized(Vec3{e.large - yy, xy, 0.0});
  } else if (yy > xx) {
    e.large_axis = {0.0, 1.0, 0.0};
  }
  return e;
}

}  // namespace

std::string_view to_string(ScanMatchStatus s) {
  return kScanMatchStatusNames.name(s);
}

Vec3 apply_scan_correction(Vec3 point, Vec3 pivot, const ScanMatchResult& r) {
  const Vec3 turned = turn_by_heading(point - pivot, r.dheading_deg);
  return pivot + turned + Vec3{r.dx, r.dy, 0.0};
}

ScanMatchResult match_scan(const std::vector<Vec3>& points, Vec3 pivot, const ScanMatchPrior& prior,
                           const MapSnapshot& map, const ScanMatchParams& params) {
  ScanMatchResult out;
  out.points = points.size();
  out.cov_xx = prior.cov_xx;
  out.cov_xy = prior.cov_xy;
  out.cov_yy = prior.cov_yy;
  out.post_sigma_heading_deg = prior.sigma_heading_deg;
  if (points.size() < std::max<std::uint32_t>(params.min_points, 1)) return out;

  // The window: 3 σ of the prior, within the configured bounds.
  const double prior_sigma_h =
      std::sqrt(std::max(0.0, eigen2(prior.cov_xx, prior.cov_xy, prior.cov_yy).large));
  const double res = map.resolution();
  const double half_m = std::clamp(3.0 * prior_sigma_h, params.min_search_m, params.max_search_m);
  const int half_cells = std::max(1, static_cast<int>(std::ceil(half_m / res)));
  const double half_deg = std::min(3.0 * prior.sigma_heading_deg, params.max_search_heading_deg);
  const int heading_steps = half_deg >= params.heading_step_deg
                                ? static_cast<int>(std::floor(half_deg / params.heading_step_deg))
                                : 0;

  // The field covers every point turned by the window's headings and shifted by its half-width.
  Vec3 lo{1e300, 1e300, 1e300}, hi{-1e300, -1e300, -1e300};
  double reach = 0.0;
  for (const Vec3& q : points) {
    lo = {std::min(lo.x, q.x), std::min(lo.y, q.y), std::min(lo.z, q.z)};
    hi = {std::max(hi.x, q.x), std::max(hi.y, q.y), std::max(hi.z, q.z)};
    reach = std::max(reach, std::hypot(q.x - pivot.x, q.y - pivot.y));
  }
  const double turn_reach = reach * std::sin(half_deg * kRadPerDegree);
  const double margin = half_m + turn_reach + 3.0 * params.point_sigma_m + 2.0 * res;
  const double zmargin = 3.0 * params.point_sigma_m + 2.0 * res;
  LikelihoodField field;
  if (!field.build(map, lo - Vec3{margin, margin, zmargin}, hi + Vec3{margin, margin, zmargin},
                   params)) {
    out.status = ScanMatchStatus::field_too_large;
    return out;
  }
  if (field.surfaces() == 0) {
    out.status = ScanMatchStatus::no_overlap;
    return out;
  }

  // Coarse: every heading step, every whole-cell shift; a point's cell index is computed once
  // per heading and shifted by the window's offsets.
  const int side = 2 * half_cells + 1;
  const int nh = 2 * heading_steps + 1;
  std::vector<double> score(static_cast<std::size_t>(side * side * nh));
  const auto slot = [&](int h, int sy, int sx) {
    return static_cast<std::size_t>((h * side + sy + half_cells) * side + sx + half_cells);
  };
  const auto nx = static_cast<std::int64_t>(field.nx());
  const auto ny = static_cast<std::int64_t>(field.ny());
  const auto nz = static_cast<std::int64_t>(field.nz());
  const float* cells = field.data();
  std::vector<std::int64_t> ix(points.size()), iy(points.size()), iz(points.size());
  for (int h = 0; h < nh; ++h) {
    const double deg = (h - heading_steps) * params.heading_step_deg;
    for (std::size_t i = 0; i < points.size(); ++i) {
      const Vec3 q = pivot + turn_by_heading(points[i] - pivot, deg);
      const Vec3 c = field.to_cells(q);
      ix[i] = static_cast<std::int64_t>(std::llround(c.x));
      iy[i] = static_cast<std::int64_t>(std::llround(c.y));
      iz[i] = static_cast<std::int64_t>(std::llround(c.z));
    }
    for (int sy = -half_cells; sy <= half_cells; ++sy) {
      for (int sx = -half_cells; sx <= half_cells; ++sx) {
        double s = 0.0;
        for (std::size_t i = 0; i < points.size(); ++i) {
          const std::int64_t x = ix[i] + sx, y = iy[i] + sy, z = iz[i];
          if (x < 0 || y < 0 || z < 0 || x >= nx || y >= ny || z >= nz) {
            s += static_cast<double>(field.floor());
          } else {
            s += static_cast<double>(cells[(z * ny + y) * nx + x]);
          }
        }
        score[slot(h, sy, sx)] = s;
      }
    }
  }

  // The surfaces, tempered, with and without the prior: spreads and the prior-weighted peak.
  const double w = params.point_weight;
  // A prior of (nearly) no spread is held at a millimetre: its inverse must stay finite.
  const double pxx = std::max(prior.cov_xx, 1e-6), pyy = std::max(prior.cov_yy, 1e-6);
  const double pxy =
      std::clamp(prior.cov_xy, -0.99 * std::sqrt(pxx * pyy), 0.99 * std::sqrt(pxx * pyy));
  const double det = pxx * pyy - pxy * pxy;
  const double ixx = pyy / det, ixy = -pxy / det, iyy = pxx / det;
  const double sh2 = std::max(1e-12, prior.sigma_heading_deg * prior.sigma_heading_deg);
  const auto prior_ll = [&](double dx, double dy, double dh) {
    return -0.5 * (dx * dx * ixx + 2.0 * dx * dy * ixy + dy * dy * iyy) - 0.5 * dh * dh / sh2;
  };
  // The peak: with the prior (the posterior's), or the likelihood's alone.
  const auto peak_prior = [&](double dx, double dy, double dh) {
    return params.peak_with_prior ? prior_ll(dx, dy, dh) : 0.0;
  };
  double top_l = -std::numeric_limits<double>::infinity();
  double top_post = top_l;
  int best_h = heading_steps, best_x = 0, best_y = 0;
  for (int h = 0; h < nh; ++h) {
    for (int sy = -half_cells; sy <= half_cells; ++sy) {
      for (int sx = -half_cells; sx <= half_cells; ++sx) {
        const double l = w * score[slot(h, sy, sx)];
        top_l = std::max(top_l, l);
        const double post =
            l + peak_prior(sx * res, sy * res, (h - heading_steps) * params.heading_step_deg);
        if (post > top_post) {
          top_post = post;
          best_h = h;
          best_x = sx;
          best_y = sy;
        }
      }
    }
  }
  double sl = 0, lx = 0, ly = 0, lh = 0, lxx = 0, lxy = 0, lyy = 0, lhh = 0;
  for (int h = 0; h < nh; ++h) {
    const double dh = (h - heading_steps) * params.heading_step_deg;
    for (int sy = -half_cells; sy <= half_cells; ++sy) {
      for (int sx = -half_cells; sx <= half_cells; ++sx) {
        const double l = w * score[slot(h, sy, sx)];
        const double pl = std::exp(l - top_l);
        const double dx = sx * res, dy = sy * res;
        sl += pl;
        lx += pl * dx;
        ly += pl * dy;
        lh += pl * dh;
        lxx += pl * dx * dx;
        lxy += pl * dx * dy;
        lyy += pl * dy * dy;
        lhh += pl * dh * dh;
      }
    }
  }
  lx /= sl;
  ly /= sl;
  lh /= sl;
  // The spread of the likelihood alone, plus the grid's own quantisation.
  const double q2 = res * res / 12.0;
  const double hq2 = params.heading_step_deg * params.heading_step_deg / 12.0;
  const double cxx = lxx / sl - lx * lx + q2;
  const double cxy = lxy / sl - lx * ly;
  const double cyy = lyy / sl - ly * ly + q2;
  const double chh = lhh / sl - lh * lh + hq2;
  const Eigen2 e = eigen2(cxx, cxy, cyy);
  out.sigma_sharp_m = std::sqrt(std::max(0.0, e.small));
  out.sigma_flat_m = std::sqrt(std::max(0.0, e.large));
  out.flat_axis = e.large_axis;
  out.sigma_heading_deg = std::sqrt(std::max(0.0, chh));

  // Refine the prior-weighted peak: a finer grid about it, the field interpolated.
  const double best_deg0 = (best_h - heading_steps) * params.heading_step_deg;
  double fdx = best_x * res, fdy = best_y * res, fdh = best_deg0;
  {
    std::vector<Vec3> turned(points.size());
    double top = -std::numeric_limits<double>::infinity();
    constexpr int kFine = 5;
    const int fine_h = heading_steps > 0 ? 2 : 0;
    for (int h = -fine_h; h <= fine_h; ++h) {
      const double deg = best_deg0 + h * params.heading_step_deg / (2.0 * std::max(1, fine_h));
      for (std::size_t i = 0; i < points.size(); ++i) {
        turned[i] = field.to_cells(pivot + turn_by_heading(points[i] - pivot, deg));
      }
      for (int fy = -kFine; fy <= kFine; ++fy) {
        for (int fx = -kFine; fx <= kFine; ++fx) {
          const double dx = best_x * res + fx * res / kFine;
          const double dy = best_y * res + fy * res / kFine;
          double s = 0.0;
          for (const Vec3& c : turned) s += field.at(c + Vec3{dx / res, dy / res, 0.0});
          const double post = w * s + peak_prior(dx, dy, deg);
          if (post > top) {
            top = post;
            fdx = dx;
            fdy = dy;
            fdh = deg;
          }
        }
      }
    }
  }

  // Overlap at the refined pose.
  std::size_t near = 0;
  for (const Vec3& q : points) {
    const Vec3 moved = pivot + turn_by_heading(q - pivot, fdh) + Vec3{fdx, fdy, 0.0};
    if (field.at(field.to_cells(moved)) >= static_cast<double>(field.near_threshold())) ++near;
  }
  out.overlap = static_cast<double>(near) / static_cast<double>(points.size());
  if (out.overlap < params.min_overlap) {
    out.status = ScanMatchStatus::no_overlap;
    return out;
  }

  // Keep only the well-conditioned directions: along the flat axis, a spread above the limit
  // means the scan does not tell where along it the ROV is (a tunnel's axis).
  const bool sharp_ok = out.sigma_sharp_m <= params.max_constrained_sigma_m;
  const bool flat_ok = out.sigma_flat_m <= params.max_constrained_sigma_m;
  out.heading_constrained =
      heading_steps > 0 && out.sigma_heading_deg <= params.max_constrained_heading_deg;
  out.constrained_axes = flat_ok ? 2 : sharp_ok ? 1 : 0;
  if (out.constrained_axes == 0 && !out.heading_constrained) {
    out.status = ScanMatchStatus::unconstrained;
    return out;
  }
  const Vec3 a = e.large_axis;   // the flat direction
  const Vec3 b{-a.y, a.x, 0.0};  // the sharp one
  double along_a = fdx * a.x + fdy * a.y;
  double along_b = fdx * b.x + fdy * b.y;
  // A correction within the match's own noise is not applied either (min_correction_sigmas).
  const double k = params.min_correction_sigmas;
  if (!flat_ok || std::abs(along_a) < k * out.sigma_flat_m) along_a = 0.0;
  if (!sharp_ok || std::abs(along_b) < k * out.sigma_sharp_m) along_b = 0.0;
  out.dx = along_a * a.x + along_b * b.x;
  out.dy = along_a * a.y + along_b * b.y;
  out.dheading_deg =
      out.heading_constrained && std::abs(fdh) >= k * out.sigma_heading_deg ? fdh : 0.0;

  // The correction's covariance: in each corrected direction the product of the prior's and the
  // likelihood's Gaussians; the prior's along the others.
  const auto var_along = [&](Vec3 u) {
    return prior.cov_xx * u.x * u.x + 2.0 * prior.cov_xy * u.x * u.y + prior.cov_yy * u.y * u.y;
  };
  const auto fused = [](double p, double l) { return p * l / (p + l); };
  const double va = flat_ok ? fused(var_along(a), e.large) : var_along(a);
  const double vb = sharp_ok ? fused(var_along(b), e.small) : var_along(b);
  out.cov_xx = va * a.x * a.x + vb * b.x * b.x;
  out.cov_xy = va * a.x * a.y + vb * b.x * b.y;
  out.cov_yy = va * a.y * a.y + vb * b.y * b.y;
  out.post_sigma_heading_deg = out.heading_constrained ? std::sqrt(fused(sh2, std::max(chh, 1e-12)))
                                                       : prior.sigma_heading_deg;
  out.status = ScanMatchStatus::matched;
  return out;
}

}  // namespace cavemap::mapping::localise
