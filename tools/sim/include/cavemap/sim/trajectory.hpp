#pragma once
// Where the simulated boat and ROV are, as functions of time (seconds since the simulation
// started): a function of time is all the GPS and tether simulators need. The simulated surveys
// provide them (boat_trajectory in world/survey_devices.hpp); a device's own tests pass simple
// ones (tests/support/trajectories.hpp).

#include <cstdint>
#include <functional>

namespace cavemap::sim {

// Flat-earth scale of a degree of latitude, ample for a survey site; and a day, for the
// devices' times of day.
inline constexpr double kMetresPerDegreeLat = 111'320.0;
inline constexpr std::int64_t kDayMs = 86'400'000;

// The boat: its GPS antenna (which the simulators also take as the tether's topside reference
// point; the lever arm between the two is configuration, never on the wire).
struct BoatState {
  double lat_deg = 0.0;
  double lon_deg = 0.0;
  double alt_msl_m = 0.0;
  double geoid_sep_m = 0.0;
  double heading_deg = 0.0;  // true
  double course_deg = 0.0;   // over ground, true
  double speed_mps = 0.0;
};
using BoatTrajectory = std::function<BoatState(double t_s)>;

// The ROV relative to the tether's topside reference point, true north-east-down, metres.
struct RovOffset {
  double north_m = 0.0;
  double east_m = 0.0;
  double down_m = 0.0;
};
using RovTrajectory = std::function<RovOffset(double t_s)>;

}  // namespace cavemap::sim
