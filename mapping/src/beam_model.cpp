#include "cavemap/mapping/beam_model.hpp"
#include "cavemap/mapping/vec3.hpp"

#include <stdexcept>

#include <fmt/format.h>

namespace cavemap::mapping {

std::string validate(const BeamModelParams& p) {
  if (!(p.in_plane_width_deg >= 0.0 && p.in_plane_width_deg < 180.0)) {
    return fmt::format("in-plane beam width {} deg is not in [0, 180)", p.in_plane_width_deg);
  }
  if (!(p.out_of_plane_width_deg >= 0.0 && p.out_of_plane_width_deg < 180.0)) {
    return fmt::format("out-of-plane beam width {} deg is not in [0, 180)",
                       p.out_of_plane_width_deg);
  }
  if (!(p.min_range_m >= 0.0 && std::isfinite(p.min_range_m))) {
    return fmt::format("min range {} m is not a distance", p.min_range_m);
  }
  if (!(p.max_range_m >= 0.0 && std::isfinite(p.max_range_m))) {
    return fmt::format("max range {} m is not a distance", p.max_range_m);
  }
  if (p.inverse_model.empty()) return "the inverse sensor model needs at least one point";
  for (std::size_t i = 0; i < p.inverse_model.size(); ++i) {
    const InversePoint& pt = p.inverse_model[i];
    if (!(pt.intensity >= 0.0 && pt.intensity <= 255.0)) {
      return fmt::format("inverse sensor model point {}: intensity {} is not in 0..255", i,
                         pt.intensity);
    }
    if (!(pt.p > 0.0 && pt.p < 1.0)) {
      return fmt::format(
          "inverse sensor model point {}: p = {} must lie strictly between 0 and 1 (a cell could "
          "never recover from 0 or 1)",
          i, pt.p);
    }
    if (i > 0 && !(pt.intensity > p.inverse_model[i - 1].intensity)) {
      return fmt::format("inverse sensor model point {}: intensities must increase", i);
    }
  }
  if (!(p.hit_intensity >= 0.0 && p.hit_intensity <= 256.0)) {
    return fmt::format("hit intensity {} is not in 0..256 (256: never)", p.hit_intensity);
  }
  if (p.shape == BeamShape::fan) return validate(p.fan);
  return {};
}

namespace {

double interpolate(const std::vector<InversePoint>& pts, double x) {
  if (x <= pts.front().intensity) return pts.front().p;
  if (x >= pts.back().intensity) return pts.back().p;
  for (std::size_t i = 1; i < pts.size(); ++i) {
    if (x <= pts[i].intensity) {
      const InversePoint& a = pts[i - 1];
      const InversePoint& b = pts[i];
      return a.p + (b.p - a.p) * (x - a.intensity) / (b.intensity - a.intensity);
    }
  }
  return pts.back().p;
}

}  // namespace

BeamModel::BeamModel(BeamModelParams params, LogOddsScale scale, double resolution_m)
    : params_(std::move(params)), scale_(scale), resolution_(resolution_m) {
  if (const std::string why = validate(params_); !why.empty()) throw std::invalid_argument(why);
  if (!(resolution_m > 0.0 && std::isfinite(resolution_m))) {
    throw std::invalid_argument(fmt::format("resolution {} m is not positive", resolution_m));
  }
  const double half = 0.5 * params_.in_plane_width_deg * kRadPerDegree;
  half_width_cos_ = std::cos(half);
  half_width_sin_ = std::sin(half);
  for (int i = 0; i < 256; ++i) {
    p_[static_cast<std::size_t>(i)] = interpolate(params_.inverse_model, i);
    // Unrounded, so a tapered weight scales the exact log-odds, not an already rounded one.
    const double steps = logit(p_[static_cast<std::size_t>(i)]) / scale_.step;
    for (int w = 0; w <= kTaperLevels; ++w) {
      delta_[static_cast<std::size_t>(w)][static_cast<std::size_t>(i)] =
          static_cast<std::int8_t>(std::clamp(std::round(steps * w / kTaperLevels), -127.0, 127.0));
    }
  }
}

int BeamModel::taper_level(double x) const {
  // x = ψ / width, in [−½, ½].
  double w = 1.0;
  switch (params_.taper) {
    case BeamTaper::none:
      break;
    case BeamTaper::cosine:
      w = std::cos(std::numbers::pi * x);
      break;
    case BeamTaper::gaussian:
      w = std::exp2(-(2.0 * x) * (2.0 * x));
      break;
  }
  return static_cast<int>(std::lround(std::clamp(w, 0.0, 1.0) * kTaperLevels));
}

bool BeamModel::accepts(const PlacedRay& ray) const {
  if (!has_finite_geometry(ray)) return false;
  if (!(ray.bin_length_m > 0.0 && std::isfinite(ray.bin_length_m))) return false;
  if (ray.bin_length_m * static_cast<double>(ray.intensities.size()) > kMaxRayRangeM) return false;
  // Unit vectors, within rounding, and a normal that is not along the beam.
  const double dn = norm(ray.direction);
  if (std::abs(dn - 1.0) > 1e-3) return false;
  if (params_.shape != BeamShape::laser) {
    const double nn = norm(ray.plane_normal);
    if (std::abs(nn - 1.0) > 1e-3) return false;
    if (norm(cross(ray.plane_normal, ray.direction)) < 0.5) return false;  // > 30° apart
  }
  return true;
}

}  // namespace cavemap::mapping
