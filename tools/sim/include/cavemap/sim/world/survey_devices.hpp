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

// The Smart Tether's own error correlation time and the GPS's (smart_tether.hpp,
// gps_receiver.hpp defaults), in survey seconds at speed 1.
inline constexpr double kTetherTauS = 5.0;
inline constexpr double kGpsTauS = 60.0;

}  // namespace cavemap::sim::world
