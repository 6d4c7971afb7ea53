#include "cavemap/sim/rov/trajectory.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

namespace cavemap::sim::rov {

Trajectory default_dive() {
  return [](double t_s) {
    const double t = std::max(0.0, t_s);   // before the start: at the surface, facing north
    constexpr double kDescentRate = 0.25;  // m/s
    constexpr double kHoldDepth = 12.0;
    constexpr double kTurnRate = 6.0;  // °/s
    constexpr double kSurfaceTemp = 18.0, kTempPerMetre = -0.1;
    RovTruth s;
    s.depth_m = std::min(kHoldDepth, kDescentRate * t);
    s.heading_deg = std::fmod(kTurnRate * t, 360.0);
    s.pitch_deg = 3.0 * std::sin(2.0 * std::numbers::pi * t / 7.0);
    s.roll_deg = 2.0 * std::sin(2.0 * std::numbers::pi * t / 5.0);
    s.water_temp_c = kSurfaceTemp + kTempPerMetre * s.depth_m;
    return s;
  };
}

Trajectory constant(RovTruth state) {
  return [state](double) { return state; };
}

}  // namespace cavemap::sim::rov
