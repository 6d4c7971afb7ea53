#include "cavemap/mapping/ray_source.hpp"

#include <cmath>
#include <numbers>

namespace cavemap::mapping {
namespace {

constexpr double kDegPerBearingUnit = 360.0 / protocol::SonarPing::kBearingUnitsPerTurn;
constexpr int kBearingAhead = protocol::SonarPing::kBearingUnitsPerTurn / 2;  // 3200

double radians(double deg) {
  return deg * std::numbers::pi / 180.0;
}

}  // namespace

std::optional<PlacedRay> place_ping(const protocol::SonarPing& ping, const FixedPose& pose) {
  if (ping.intensities.empty()) return std::nullopt;
  double bin = ping.bin_length_m;
  if (!(bin > 0.0) && ping.range_m > 0.0) {
    bin = ping.range_m / static_cast<double>(ping.intensities.size());
  }
  if (!(bin > 0.0 && std::isfinite(bin))) return std::nullopt;

  const protocol::SonarMounting& m = ping.mounting;
  double alpha_deg =
      (static_cast<int>(ping.bearing) - kBearingAhead) * kDegPerBearingUnit + m.bearing_offset_deg;
  if (m.inverted) alpha_deg = -alpha_deg;
  const double a = radians(alpha_deg);
  const double h = radians(pose.heading_deg);
  // Body axes in the local east-north-up frame, heading clockwise from north.
  const Vec3 forward{std::sin(h), std::cos(h), 0.0};
  const Vec3 starboard{std::cos(h), -std::sin(h), 0.0};
  const Vec3 up{0.0, 0.0, 1.0};

  PlacedRay ray;
  ray.time_ns = ping.time.utc_ns;
  ray.origin = pose.position + forward * m.offset_forward_m + starboard * m.offset_starboard_m -
               up * m.offset_down_m;
  switch (m.orientation) {
    case protocol::SonarOrientation::horizontal:
      ray.direction = forward * std::cos(a) + starboard * std::sin(a);
      ray.plane_normal = up;
      break;
    case protocol::SonarOrientation::vertical_athwartships:
      ray.direction = up * std::cos(a) + starboard * std::sin(a);
      ray.plane_normal = forward;
      break;
    case protocol::SonarOrientation::vertical_fore_aft:
      ray.direction = up * std::cos(a) + forward * std::sin(a);
      ray.plane_normal = starboard;
      break;
  }
  ray.bin_length_m = bin;
  ray.intensities = ping.intensities;
  ray.sigma_m = 0.0;  // a fixed pose claims no uncertainty; the estimator will
  return ray;
}

void FixedPoseRaySource::on_record(std::string_view /*device*/, const protocol::Record& record,
                                   const Sink& sink) {
  const auto* ping = std::get_if<protocol::SonarPing>(&record);
  if (ping == nullptr) return;
  if (auto ray = place_ping(*ping, pose_)) {
    sink(std::move(*ray));
  } else {
    ++rejected_;
  }
}

}  // namespace cavemap::mapping
