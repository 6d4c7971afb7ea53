#pragma once
// A survey as the trajectories the GPS and Smart Tether simulators take (sim/trajectory.hpp):
// the boat in WGS84 (from the world's anchor, GeographicLib's LocalCartesian, the frame the
// pose estimator maps back into), and the ROV's true offset from the boat's antenna, north-
// east-down. The tether simulator adds its own error; GPS dropouts are the caller's to apply
// (poll Survey::gps_valid(t) and call set_fix), as is any other device's timing.

#include <memory>

#include "cavemap/sim/trajectory.hpp"
#include "cavemap/sim/world/survey.hpp"

namespace cavemap::sim::world {

[[nodiscard]] BoatTrajectory boat_trajectory(std::shared_ptr<const Survey> survey, GeoPoint anchor);
[[nodiscard]] RovTrajectory rov_trajectory(std::shared_ptr<const Survey> survey);

}  // namespace cavemap::sim::world
