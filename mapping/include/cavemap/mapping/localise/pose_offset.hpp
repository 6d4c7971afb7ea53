#pragma once
// A correction of the pose estimator's ROV pose: a shift of the ROV's reference point and a turn
// of its heading. Applied to a placed ray it moves the transducer with the vehicle and turns the
// beam about the vehicle's reference point (where the tether and the depth gauge refer to), not
// about the head: a compass error turns the whole ROV, head offsets included.

#include "cavemap/mapping/placed_ray.hpp"
#include "cavemap/mapping/pose/rov_state.hpp"
#include "cavemap/mapping/vec3.hpp"

namespace cavemap::mapping::localise {

struct PoseOffset {
  Vec3 shift;                // metres, local frame (x east, y north, z up)
  double heading_deg = 0.0;  // added to the true heading (clockwise from north)
  friend bool operator==(const PoseOffset&, const PoseOffset&) = default;
};

// A vector of the local frame turned as the vehicle turns when its heading grows by heading_deg
// (clockwise seen from above).
[[nodiscard]] Vec3 turn_by_heading(Vec3 v, double heading_deg);

// The ray as it would have been placed with the corrected pose; `raw_state` is the state the
// pose estimator placed it with.
[[nodiscard]] PlacedRay corrected_ray(const PlacedRay& raw_ray, const pose::RovState& raw_state,
                                      const PoseOffset& offset);
// The same geometry written into `out` (which keeps its own bins): no allocation per particle.
void correct_geometry(const PlacedRay& raw_ray, const pose::RovState& raw_state,
                      const PoseOffset& offset, PlacedRay& out);
// The state with its position shifted and its heading turned (wrapped to [0, 360)).
[[nodiscard]] pose::RovState corrected_state(const pose::RovState& raw_state,
                                             const PoseOffset& offset);

}  // namespace cavemap::mapping::localise
