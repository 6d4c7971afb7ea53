#include "cavemap/sim/world/head_pose.hpp"

#include <cmath>

#include "angles.hpp"

namespace cavemap::sim::world {

Vec3 body_to_local(Vec3 v, double heading_deg, double pitch_deg, double roll_deg) {
  const double cy = std::cos(heading_deg * kDeg), sy = std::sin(heading_deg * kDeg);
  const double cp = std::cos(pitch_deg * kDeg), sp = std::sin(pitch_deg * kDeg);
  const double cr = std::cos(roll_deg * kDeg), sr = std::sin(roll_deg * kDeg);
  // R = Rz(heading) Ry(pitch) Rx(roll): body (forward, starboard, down) to north-east-down.
  const double north =
      cy * cp * v.x + (cy * sp * sr - sy * cr) * v.y + (cy * sp * cr + sy * sr) * v.z;
  const double east =
      sy * cp * v.x + (sy * sp * sr + cy * cr) * v.y + (sy * sp * cr - cy * sr) * v.z;
  const double down = -sp * v.x + cp * sr * v.y + cp * cr * v.z;
  return {east, north, -down};
}

HeadFrame head_frame(const RovPose& rov, const protocol::SonarMounting& mounting) {
  constexpr Vec3 forward{1.0, 0.0, 0.0}, starboard{0.0, 1.0, 0.0}, up{0.0, 0.0, -1.0};
  Vec3 ahead = forward, right = starboard;
  switch (mounting.orientation) {
    case protocol::SonarOrientation::horizontal:
      break;
    case protocol::SonarOrientation::vertical_athwartships:
      ahead = up;
      right = starboard;
      break;
    case protocol::SonarOrientation::vertical_fore_aft:
      ahead = up;
      right = forward;
      break;
  }
  // The alignment offset turns the bearing zero: a bearing b points where b + offset would on
  // a perfectly aligned head (for an inverted head, where offset - b would).
  const double c = std::cos(mounting.bearing_offset_deg * kDeg);
  const double s = std::sin(mounting.bearing_offset_deg * kDeg);
  const double sign = mounting.inverted ? -1.0 : 1.0;
  const Vec3 a0 = ahead, r0 = right;
  ahead = a0 * c + r0 * s;
  right = (a0 * -s + r0 * c) * sign;
  const auto to_local = [&](Vec3 v) {
    return body_to_local(v, rov.heading_deg, rov.pitch_deg, rov.roll_deg);
  };
  const Vec3 offset{mounting.offset_forward_m, mounting.offset_starboard_m, mounting.offset_down_m};
  return {rov.position + to_local(offset), mapping::normalized(to_local(ahead)),
          mapping::normalized(to_local(right))};
}

BeamPose beam_at(const HeadFrame& head, double angle_rad) {
  return {head.origin, head.ahead * std::cos(angle_rad) + head.right * std::sin(angle_rad),
          mapping::cross(head.ahead, head.right)};
}

}  // namespace cavemap::sim::world
