#include "cavemap/mapping/localise/ping_likelihood.hpp"
#include "cavemap/mapping/vec3.hpp"

#include <cmath>
#include <stdexcept>

#include <fmt/format.h>

namespace cavemap::mapping::localise {

std::string validate(const PingLikelihoodParams& p) {
  if (!(p.range_sigma_m > 0.0 && p.range_sigma_m <= 10.0)) {
    return fmt::format("range_sigma_m {} is not in (0, 10]", p.range_sigma_m);
  }
  if (!(p.outlier_weight > 0.0 && p.outlier_weight < 1.0)) {
    return fmt::format("outlier_weight {} is not in (0, 1)", p.outlier_weight);
  }
  if (!(p.unexplained_sigmas >= 0.0 && p.unexplained_sigmas <= 10.0)) {
    return fmt::format("unexplained_sigmas {} is not in 0..10", p.unexplained_sigmas);
  }
  if (!(p.occupied_p > 0.5 && p.occupied_p < 1.0)) {
    return fmt::format("occupied_p {} is not in (0.5, 1)", p.occupied_p);
  }
  if (!(p.free_p > 0.0 && p.free_p < 0.5)) {
    return fmt::format("free_p {} is not in (0, 0.5)", p.free_p);
  }
  if (p.in_plane_rays < 1 || p.in_plane_rays > 8 || p.out_of_plane_rays < 1 ||
      p.out_of_plane_rays > 8) {
    return fmt::format("sub-rays {} × {} are not in 1..8 each", p.in_plane_rays,
                       p.out_of_plane_rays);
  }
  if (!(p.in_plane_width_deg >= 0.0 && p.in_plane_width_deg < 90.0) ||
      !(p.out_of_plane_width_deg >= 0.0 && p.out_of_plane_width_deg < 120.0)) {
    return fmt::format("beam widths {} × {} deg are not in [0, 90) × [0, 120)",
                       p.in_plane_width_deg, p.out_of_plane_width_deg);
  }
  if (!(p.min_range_m >= 0.0 && p.min_range_m <= 1000.0)) {
    return fmt::format("min_range_m {} is not in 0..1000", p.min_range_m);
  }
  if (!(p.no_return_range_m >= 0.0)) {
    return fmt::format("no_return_range_m {} is not a distance", p.no_return_range_m);
  }
  if (!(std::abs(p.return_offset_m) <= 1.0)) {
    return fmt::format("return_offset_m {} is not in -1..1", p.return_offset_m);
  }
  if (std::string why = validate(p.wall_slope); !why.empty()) return why;
  return validate(p.detection);
}

void follow_sensor_model(PingLikelihoodParams& params, const BeamModelParams& beam) {
  params.detection = beam.fan.detection;
  params.wall_slope = wall_slope_params(beam.fan);
  params.no_return_range_m = beam.shape == BeamShape::fan ? beam.fan.free_without_return_m
                                                          : std::numeric_limits<double>::infinity();
  params.return_offset_m = beam.shape == BeamShape::fan ? beam.fan.arc_offset_m : 0.0;
}

namespace {

// n angles spread evenly over ±width/2 (the axis alone for n = 1).
void spread(int n, double width_deg, double* sines, double* cosines) {
  for (int i = 0; i < n; ++i) {
    const double f = n == 1 ? 0.0 : -0.5 + static_cast<double>(i) / (n - 1);
    const double a = f * width_deg * kRadPerDegree;
    sines[i] = std::sin(a);
    cosines[i] = std::cos(a);
  }
}

}  // namespace

PingLikelihood::PingLikelihood(PingLikelihoodParams params, LogOddsScale scale, double resolution_m)
    : params_(std::move(params)),
      resolution_(resolution_m),
      occupied_value_(scale.value_for(params_.occupied_p)),
      free_value_(scale.value_for(params_.free_p)),
      reader_(params_.detection, params_.wall_slope) {
  if (const std::string why = validate(params_); !why.empty()) throw std::invalid_argument(why);
  if (!(resolution_m > 0.0 && std::isfinite(resolution_m))) {
    throw std::invalid_argument(fmt::format("resolution {} m is not positive", resolution_m));
  }
  // A probability that rounds onto 128 would make every unknown cell a surface (or water).
  occupied_value_ = std::max<std::uint8_t>(occupied_value_, kUnknownCell + 1);
  free_value_ = std::min<std::uint8_t>(free_value_, kUnknownCell - 1);
  spread(params_.in_plane_rays, params_.in_plane_width_deg, sin_in_, cos_in_);
  spread(params_.out_of_plane_rays, params_.out_of_plane_width_deg, sin_out_, cos_out_);
}

PingMeasurement PingLikelihood::read(const PlacedRay& ray) {
  PingMeasurement m;
  if (ray.intensities.empty() || !(ray.bin_length_m > 0.0 && std::isfinite(ray.bin_length_m))) {
    return m;
  }
  const PingReading r = ray.reading ? *ray.reading : reader_.read(ray);
  m.reading = r;
  m.end_m = ray.bin_length_m * static_cast<double>(ray.intensities.size());
  m.near_m = std::min(m.end_m, r.near_field_bins * ray.bin_length_m);
  if (r.learning || r.blocked_in_near_field) return m;
  m.usable = true;
  if (r.first) {
    // Where the fan model puts the wall it saw (fan_model.hpp: the centre of power, moved by
    // arc_offset_m), so a pose that agrees with the map agrees with it at the range the map
    // was made with.
    const double at = r.first->centroid_bin * ray.bin_length_m + params_.return_offset_m;
    // A return nearer than what is compared hides everything behind it: no evidence.
    if (at < params_.min_range_m) {
      m.usable = false;
      return m;
    }
    m.return_m = at;
  }
  return m;
}

double PingLikelihood::score(double sigmas) const {
  const double eps = params_.outlier_weight;
  if (!std::isfinite(sigmas)) return std::log(eps);
  return std::log(eps + (1.0 - eps) * std::exp(-0.5 * sigmas * sigmas));
}

}  // namespace cavemap::mapping::localise
