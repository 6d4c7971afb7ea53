#pragma once
// Test fixtures for the simulated GPS and Smart Tether: a boat and an ROV as simple functions of
// time (the device simulators' interface, cavemap/sim/trajectory.hpp). `cavemap sim` and the
// accuracy tests drive the same simulators from the simulated worlds' surveys instead
// (world/survey_devices.hpp); these are for tests of one device's protocol.

#include "cavemap/sim/trajectory.hpp"

namespace cavemap::test {

// A boat at anchor: it swings slowly about its anchor (heading oscillates), barely moving.
[[nodiscard]] sim::BoatTrajectory anchored_boat(double lat_deg, double lon_deg, double heading_deg);
// A boat steaming on a constant course and speed from a start point (flat-earth, fine for the
// few hundred metres a survey covers).
[[nodiscard]] sim::BoatTrajectory steaming_boat(double lat_deg, double lon_deg, double course_deg,
                                                double speed_mps);
// An ROV that dives to `depth_m` and circles `radius_m` around a point `distance_m` north of
// the boat, one lap per `period_s`.
[[nodiscard]] sim::RovTrajectory circling_rov(double distance_m, double radius_m, double depth_m,
                                              double period_s);

}  // namespace cavemap::test
