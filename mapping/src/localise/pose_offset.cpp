#include "cavemap/mapping/localise/pose_offset.hpp"

#include <cmath>

namespace cavemap::mapping::localise {

Vec3 turn_by_heading(Vec3 v, double heading_deg) {
  // Heading is clockwise from north: a larger heading turns east-north vectors clockwise.
  const double a = heading_deg * kRadPerDegree;
  const double c = std::cos(a), s = std::sin(a);
  return {c * v.x + s * v.y, -s * v.x + c * v.y, v.z};
}

void correct_geometry(const PlacedRay& raw_ray, const pose::RovState& raw_state,
                      const PoseOffset& offset, PlacedRay& out) {
  const Vec3 pivot = raw_state.position;
  out.time_ns = raw_ray.time_ns;
  out.origin = pivot + offset.shift + turn_by_heading(raw_ray.origin - pivot, offset.heading_deg);
  out.direction = turn_by_heading(raw_ray.direction, offset.heading_deg);
  out.plane_normal = turn_by_heading(raw_ray.plane_normal, offset.heading_deg);
  out.bin_length_m = raw_ray.bin_length_m;
  out.sigma_m = raw_ray.sigma_m;
  out.water_surface_z = raw_ray.water_surface_z;
}

PlacedRay corrected_ray(const PlacedRay& raw_ray, const pose::RovState& raw_state,
                        const PoseOffset& offset) {
  PlacedRay out;
  correct_geometry(raw_ray, raw_state, offset, out);
  out.intensities = raw_ray.intensities;
  out.reading = raw_ray.reading;
  return out;
}

pose::RovState corrected_state(const pose::RovState& raw_state, const PoseOffset& offset) {
  pose::RovState s = raw_state;
  s.position = raw_state.position + offset.shift;
  double h = std::fmod(raw_state.heading_deg + offset.heading_deg, 360.0);
  if (h < 0.0) h += 360.0;
  s.heading_deg = h;
  return s;
}

}  // namespace cavemap::mapping::localise
