#pragma once
// Where a sonar beam starts and points, in the local frame, from the ROV's state, the head's
// mounting and the ping's bearing (docs/pose.md has the pictures in words).
//
// ROV body axes are forward, starboard, down (x, y, z). The bearing, in degrees from the
// head's "ahead" mark (seanet.md §6: 3200 = ahead, increasing clockwise on an upright head),
// is φ = ±(bearing - 3200) · 0.05625° + bearing_offset_deg, minus for an inverted head. The
// beam then points along cos φ · a + sin φ · r, where the mounting gives a ("ahead") and
// r (bearing +90°):
//
//   horizontal              a = forward  r = starboard   scans the horizontal plane
//   vertical_athwartships   a = up       r = starboard   cross-sections across the ROV
//   vertical_fore_aft       a = up       r = forward     the vertical plane along the ROV
//
// so 0 ("astern") is aft, down, down respectively. The scan-plane normal is a × r, the axis
// the beam turns about as the raw bearing increases (its sign flips for an inverted head).
// The body turns into the local frame by the ROV's heading, pitch and roll (Z-Y-X, nose up and
// starboard down positive; both zero unless telemetry gives them).

#include <cstdint>

#include "cavemap/mapping/pose/rov_state.hpp"
#include "cavemap/mapping/vec3.hpp"
#include "cavemap/protocol/records/sonar.hpp"

namespace cavemap::mapping::pose {

struct BeamGeometry {
  Vec3 origin;        // the transducer, local frame
  Vec3 direction;     // unit
  Vec3 plane_normal;  // unit
};

// A vector in ROV body axes (forward, starboard, down) to the local frame (east, north, up).
[[nodiscard]] Vec3 body_to_local(Vec3 forward_starboard_down, double heading_deg, double pitch_deg,
                                 double roll_deg);

[[nodiscard]] BeamGeometry beam_geometry(const RovState& state,
                                         const protocol::SonarMounting& mounting,
                                         std::uint16_t bearing);

}  // namespace cavemap::mapping::pose
