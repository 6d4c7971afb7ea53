#pragma once
// Where a sonar head on the ROV is, and where its bearings point, in the local frame: the
// simulator's ground truth, in the conventions the pose estimator uses to undo it
// (protocol::SonarMounting; seanet.md §6; docs/pose.md on branch `pose`):
//   - ROV body axes forward, starboard, down; heading clockwise from north, then pitch (nose
//     up) and roll (starboard down), Z-Y-X;
//   - the head's "ahead" (bearing 3200) and "right" (bearing 4800 on an upright head) are
//       horizontal              ahead = forward  right = starboard
//       vertical_athwartships   ahead = up       right = starboard  (cross-sections)
//       vertical_fore_aft       ahead = up       right = forward
//     an inverted head's right is the other way, and bearing_offset_deg turns both about the
//     scan-plane normal;
//   - the beam at angle phi from ahead (positive towards right: SceneRequest::angle_rad) points
//     along cos(phi) ahead + sin(phi) right, in the scan plane whose normal is ahead x right.

#include "cavemap/protocol/records/sonar.hpp"
#include "cavemap/sim/world/echo_model.hpp"

namespace cavemap::sim::world {

struct RovPose {
  Vec3 position;  // the ROV's reference point, local frame
  double heading_deg = 0.0;
  double pitch_deg = 0.0;
  double roll_deg = 0.0;
};

struct HeadFrame {
  Vec3 origin;  // the transducer
  Vec3 ahead;   // unit: the beam at bearing 3200
  Vec3 right;   // unit: the beam at +90 degrees of bearing
};

// A vector in ROV body axes (forward, starboard, down) in the local frame (east, north, up).
[[nodiscard]] Vec3 body_to_local(Vec3 forward_starboard_down, double heading_deg, double pitch_deg,
                                 double roll_deg);

[[nodiscard]] HeadFrame head_frame(const RovPose& rov, const protocol::SonarMounting& mounting);

// The beam at angle_rad from ahead, positive towards right.
[[nodiscard]] BeamPose beam_at(const HeadFrame& head, double angle_rad);

}  // namespace cavemap::sim::world
