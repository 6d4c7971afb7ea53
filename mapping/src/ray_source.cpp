#include "cavemap/mapping/ray_source.hpp"

#include <cmath>

#include "cavemap/mapping/head_geometry.hpp"

namespace cavemap::mapping {

std::optional<PlacedRay> place_ping(const protocol::SonarPing& ping, const FixedPose& pose) {
  if (ping.intensities.empty()) return std::nullopt;
  double bin = ping.bin_length_m;
  if (!(bin > 0.0) && ping.range_m > 0.0) {
    bin = ping.range_m / static_cast<double>(ping.intensities.size());
  }
  if (!(bin > 0.0 && std::isfinite(bin))) return std::nullopt;

  const Beam beam = beam_of(BodyPose{pose.position, pose.heading_deg}, ping.mounting, ping.bearing);
  PlacedRay ray;
  ray.time_ns = ping.time.utc_ns;
  ray.origin = beam.origin;
  ray.direction = beam.direction;
  ray.plane_normal = beam.plane_normal;
  ray.water_surface_z = pose.water_surface_z;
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
