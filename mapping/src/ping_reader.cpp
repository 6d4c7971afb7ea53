#include "cavemap/mapping/ping_reader.hpp"

#include <cmath>
#include <numbers>
#include <stdexcept>

#include <fmt/format.h>

namespace cavemap::mapping {
namespace {

// The previous ping gives the slope when it lies in the same scan plane (its plane turned by at
// most kMaxPlaneTurn, its return within kMaxOffPlaneM of this plane) and one or a few bearing
// steps away (the Micron steps 0.45° to 3.6°).
constexpr double kMaxPlaneTurn = 2.0 * kRadPerDegree;
constexpr double kMaxOffPlaneM = 0.2;
constexpr double kMinStep = 0.3 * kRadPerDegree;
constexpr double kMaxStep = 4.0 * kRadPerDegree;

}  // namespace

std::string validate(const WallSlopeParams& p) {
  if (!(p.max_incidence_deg >= 0.0 && p.max_incidence_deg < 90.0)) {
    return fmt::format("wall slope max_incidence_deg {} is not in [0, 90)", p.max_incidence_deg);
  }
  if (!(p.max_gap_s >= 0.0 && p.max_gap_s <= 60.0)) {
    return fmt::format("wall slope max_gap_s {} is not in 0..60", p.max_gap_s);
  }
  return "";
}

double usable_wall_slope(double slope, double range_m, double max_incidence_deg) {
  const double max_incidence = max_incidence_deg * kRadPerDegree;
  if (!(max_incidence > 0.0 && max_incidence < 0.5 * std::numbers::pi)) return 0.0;
  if (!std::isfinite(slope) || !(range_m > 0.0)) return 0.0;
  return std::abs(slope) <= range_m * std::tan(max_incidence) ? slope : 0.0;
}

PingReader::PingReader(EchoDetectorParams detection, WallSlopeParams slope)
    : detector_(detection), slope_(slope) {
  if (const std::string why = validate(slope_); !why.empty()) throw std::invalid_argument(why);
}

PingReading PingReader::read(const PlacedRay& ray) {
  PingReading r = detector_.read(ray.intensities, ray.bin_length_m);
  const bool had_previous = previous_valid_;
  previous_valid_ = false;
  if (r.learning || r.blocked_in_near_field || !r.first) return r;
  if (!has_finite_geometry(ray)) return r;
  if (!(norm(ray.direction) > 1e-9)) return r;
  const Vec3 d = normalized(ray.direction);
  const Vec3 n_off_axis = ray.plane_normal - d * dot(ray.plane_normal, d);
  if (!(norm(n_off_axis) > 1e-6)) return r;
  const Vec3 n = normalized(n_off_axis);
  const Vec3 u = cross(n, d);  // the in-plane angle grows towards u, as in the fan model
  const double range = r.first->centroid_bin * ray.bin_length_m;
  const Vec3 point = ray.origin + d * range;

  // In doubles: a log's times are not trusted not to overflow a difference of int64s.
  const double gap_s =
      (static_cast<double>(ray.time_ns) - static_cast<double>(previous_time_ns_)) * 1e-9;
  if (had_previous && gap_s > 0.0 && gap_s <= slope_.max_gap_s &&
      std::abs(dot(previous_normal_, n)) >= std::cos(kMaxPlaneTurn)) {
    const Vec3 q = previous_point_ - ray.origin;
    const double along = dot(q, d), across = dot(q, u);
    const double theta = std::atan2(across, along);
    if (std::abs(dot(q, n)) <= kMaxOffPlaneM && std::abs(theta) >= kMinStep &&
        std::abs(theta) <= kMaxStep) {
      // The line through the two returns: its range changes by this per radian at the beam.
      const double slope = (std::hypot(along, across) - range) / theta;
      r.wall_slope = usable_wall_slope(slope, range, slope_.max_incidence_deg);
    }
  }
  previous_valid_ = true;
  previous_time_ns_ = ray.time_ns;
  previous_point_ = point;
  previous_normal_ = n;
  return r;
}

}  // namespace cavemap::mapping
