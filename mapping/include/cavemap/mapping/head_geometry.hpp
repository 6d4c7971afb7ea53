#pragma once
// Where a sonar head's beam is in the local frame: the one place that turns the head's mounting
// (protocol::SonarMounting) and a ping's bearing into a beam (docs/sonar.md, "Mounting").
// The pose estimator, the fixed-pose placement and the simulated worlds all use it.
//
// Frames:
//   - local: x east, y north, z up (metres);
//   - ROV body: forward, starboard, down; the body turns into the local frame by the heading
//     (clockwise from north), then the pitch (nose up) and the roll (starboard down): Z-Y-X;
//   - the head: its "ahead" (bearing 3200) and its "right" (where an upright head's beam points
//     90° of bearing later), by mounting:
//
//       horizontal              ahead = forward  right = starboard   scans the horizontal plane
//       vertical_athwartships   ahead = up       right = starboard   cross-sections across the ROV
//       vertical_fore_aft       ahead = up       right = forward     the vertical plane along it
//
//     bearing_offset_deg (the alignment calibration) turns both about the scan-plane normal,
//     towards the vehicle's right; an inverted head's right is then the other way. So a bearing
//     b points where b + offset would on a perfectly aligned upright head, and where
//     offset − b would on an inverted one: the offset says how the head sits on the vehicle, in
//     the vehicle's frame, whichever way up it is;
//   - a beam at angle φ from ahead (positive towards right) points along cos φ·ahead + sin φ·right
//     in the scan plane, whose normal is ahead × right;
//   - the transducer sits at the ROV's reference point plus the mounting offsets (forward,
//     starboard, down), turned by the attitude.

#include <cstdint>

#include "cavemap/mapping/vec3.hpp"
#include "cavemap/protocol/records/sonar.hpp"

namespace cavemap::mapping {

// The ROV's pose in the local frame.
struct BodyPose {
  Vec3 position;  // the reference point
  double heading_deg = 0.0;
  double pitch_deg = 0.0;
  double roll_deg = 0.0;
};

// A vector in ROV body axes (forward, starboard, down) in the local frame (east, north, up).
[[nodiscard]] Vec3 body_to_local(Vec3 forward_starboard_down, double heading_deg, double pitch_deg,
                                 double roll_deg);

// The head in the local frame: the transducer and two unit axes in its scan plane.
struct HeadFrame {
  Vec3 origin;
  Vec3 ahead;  // the beam at bearing 3200
  Vec3 right;  // the beam 90° of bearing later
  [[nodiscard]] Vec3 normal() const { return cross(ahead, right); }
};

struct Beam {
  Vec3 origin;        // the transducer
  Vec3 direction;     // unit, the beam's axis
  Vec3 plane_normal;  // unit, the scan plane's normal: the beam's wide axis lies along it
};

[[nodiscard]] HeadFrame head_frame(const BodyPose& rov, const protocol::SonarMounting& mounting);
// The beam at angle_rad from the head's ahead, positive towards its right.
[[nodiscard]] Beam beam_at(const HeadFrame& head, double angle_rad);
// The beam of a ping's raw bearing (1/16 gradian, 3200 = ahead): beam_at(head_frame(...),
// SonarPing::head_angle_rad of the bearing).
[[nodiscard]] Beam beam_of(const BodyPose& rov, const protocol::SonarMounting& mounting,
                           std::uint16_t bearing);

}  // namespace cavemap::mapping
