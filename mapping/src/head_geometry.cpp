#include "cavemap/mapping/head_geometry.hpp"

#include <cmath>

namespace cavemap::mapping {
namespace {

// Body axes: forward, starboard, down.
constexpr Vec3 kForward{1.0, 0.0, 0.0};
constexpr Vec3 kStarboard{0.0, 1.0, 0.0};
constexpr Vec3 kUp{0.0, 0.0, -1.0};

}  // namespace

Vec3 body_to_local(Vec3 v, double heading_deg, double pitch_deg, double roll_deg) {
  const double cy = std::cos(heading_deg * kRadPerDegree),
               sy = std::sin(heading_deg * kRadPerDegree);
  const double cp = std::cos(pitch_deg * kRadPerDegree), sp = std::sin(pitch_deg * kRadPerDegree);
  const double cr = std::cos(roll_deg * kRadPerDegree), sr = std::sin(roll_deg * kRadPerDegree);
  // R = Rz(heading) Ry(pitch) Rx(roll): body (forward, starboard, down) to north-east-down.
  const double north =
      cy * cp * v.x + (cy * sp * sr - sy * cr) * v.y + (cy * sp * cr + sy * sr) * v.z;
  const double east =
      sy * cp * v.x + (sy * sp * sr + cy * cr) * v.y + (sy * sp * cr - cy * sr) * v.z;
  const double down = -sp * v.x + cp * sr * v.y + cp * cr * v.z;
  return {east, north, -down};
}

HeadFrame head_frame(const BodyPose& rov, const protocol::SonarMounting& mounting) {
  Vec3 ahead = kForward, right = kStarboard;
  switch (mounting.orientation) {
    case protocol::SonarOrientation::horizontal:
      break;
    case protocol::SonarOrientation::vertical_athwartships:
      ahead = kUp;
      right = kStarboard;
      break;
    case protocol::SonarOrientation::vertical_fore_aft:
      ahead = kUp;
      right = kForward;
      break;
  }
  // The alignment offset turns both axes about the scan plane's normal, towards the vehicle's
  // right; then an inverted head's bearings run the other way.
  const double c = std::cos(mounting.bearing_offset_deg * kRadPerDegree);
  const double s = std::sin(mounting.bearing_offset_deg * kRadPerDegree);
  const Vec3 a0 = ahead, r0 = right;
  ahead = a0 * c + r0 * s;
  right = r0 * c - a0 * s;
  if (mounting.inverted) right = right * -1.0;
  const auto to_local = [&](Vec3 v) {
    return body_to_local(v, rov.heading_deg, rov.pitch_deg, rov.roll_deg);
  };
  const Vec3 offset{mounting.offset_forward_m, mounting.offset_starboard_m, mounting.offset_down_m};
  return {rov.position + to_local(offset), normalized(to_local(ahead)),
          normalized(to_local(right))};
}

Beam beam_at(const HeadFrame& head, double angle_rad) {
  return {head.origin,
          normalized(head.ahead * std::cos(angle_rad) + head.right * std::sin(angle_rad)),
          normalized(head.normal())};
}

Beam beam_of(const BodyPose& rov, const protocol::SonarMounting& mounting, std::uint16_t bearing) {
  protocol::SonarPing ping;
  ping.bearing = bearing;
  return beam_at(head_frame(rov, mounting), ping.head_angle_rad());
}

}  // namespace cavemap::mapping
