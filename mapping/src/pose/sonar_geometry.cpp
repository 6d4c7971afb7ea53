#include "cavemap/mapping/pose/sonar_geometry.hpp"

#include <cmath>

#include "cavemap/mapping/pose/angles.hpp"

namespace cavemap::mapping::pose {
namespace {

constexpr Vec3 kForward{1.0, 0.0, 0.0};
constexpr Vec3 kStarboard{0.0, 1.0, 0.0};
constexpr Vec3 kUp{0.0, 0.0, -1.0};  // body z is down

struct Axes {
  Vec3 ahead;  // bearing 3200
  Vec3 right;  // bearing 4800 on an upright head
};

Axes axes_of(protocol::SonarOrientation o) {
  switch (o) {
    case protocol::SonarOrientation::horizontal:
      return {kForward, kStarboard};
    case protocol::SonarOrientation::vertical_athwartships:
      return {kUp, kStarboard};
    case protocol::SonarOrientation::vertical_fore_aft:
      return {kUp, kForward};
  }
  return {kForward, kStarboard};
}

}  // namespace

Vec3 body_to_local(Vec3 v, double heading_deg, double pitch_deg, double roll_deg) {
  const double cy = std::cos(deg_to_rad(heading_deg));
  const double sy = std::sin(deg_to_rad(heading_deg));
  const double cp = std::cos(deg_to_rad(pitch_deg));
  const double sp = std::sin(deg_to_rad(pitch_deg));
  const double cr = std::cos(deg_to_rad(roll_deg));
  const double sr = std::sin(deg_to_rad(roll_deg));
  // R = Rz(heading) · Ry(pitch) · Rx(roll): body (forward, starboard, down) to north-east-down.
  const double north =
      cy * cp * v.x + (cy * sp * sr - sy * cr) * v.y + (cy * sp * cr + sy * sr) * v.z;
  const double east =
      sy * cp * v.x + (sy * sp * sr + cy * cr) * v.y + (sy * sp * cr - cy * sr) * v.z;
  const double down = -sp * v.x + cp * sr * v.y + cp * cr * v.z;
  return {east, north, -down};
}

BeamGeometry beam_geometry(const RovState& state, const protocol::SonarMounting& mounting,
                           std::uint16_t bearing) {
  const double sign = mounting.inverted ? -1.0 : 1.0;
  const double phi =
      deg_to_rad(sign * bearing_from_ahead_deg(bearing) + mounting.bearing_offset_deg);
  const Axes axes = axes_of(mounting.orientation);
  const Vec3 direction_body = std::cos(phi) * axes.ahead + std::sin(phi) * axes.right;
  const Vec3 normal_body = sign * cross(axes.ahead, axes.right);
  const Vec3 offset_body{mounting.offset_forward_m, mounting.offset_starboard_m,
                         mounting.offset_down_m};
  const auto to_local = [&](Vec3 v) {
    return body_to_local(v, state.heading_deg, state.pitch_deg, state.roll_deg);
  };
  return {state.position + to_local(offset_body), normalized(to_local(direction_body)),
          normalized(to_local(normal_body))};
}

}  // namespace cavemap::mapping::pose
