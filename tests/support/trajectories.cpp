#include "trajectories.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

namespace cavemap::test {
namespace {

double wrap_360(double deg) {
  const double w = std::fmod(deg, 360.0);
  return w < 0.0 ? w + 360.0 : w;
}

}  // namespace

sim::BoatTrajectory anchored_boat(double lat_deg, double lon_deg, double heading_deg) {
  return [=](double t) {
    sim::BoatState b;
    // Swinging at anchor: +-20 degrees over ten minutes, a metre of drift around the anchor.
    const double swing = 20.0 * std::sin(2.0 * std::numbers::pi * t / 600.0);
    b.heading_deg = wrap_360(heading_deg + swing);
    b.lat_deg = lat_deg + std::cos(2.0 * std::numbers::pi * t / 600.0) / sim::kMetresPerDegreeLat;
    b.lon_deg = lon_deg;
    b.geoid_sep_m = 23.7;
    b.speed_mps = 2.0 * std::numbers::pi / 600.0;
    b.course_deg = wrap_360(b.heading_deg + 90.0);
    return b;
  };
}

sim::BoatTrajectory steaming_boat(double lat_deg, double lon_deg, double course_deg,
                                  double speed_mps) {
  return [=](double t) {
    sim::BoatState b;
    const double c = course_deg * std::numbers::pi / 180.0;
    const double d = speed_mps * t;
    b.lat_deg = lat_deg + d * std::cos(c) / sim::kMetresPerDegreeLat;
    b.lon_deg =
        lon_deg +
        d * std::sin(c) / (sim::kMetresPerDegreeLat * std::cos(lat_deg * std::numbers::pi / 180.0));
    b.heading_deg = course_deg;
    b.course_deg = course_deg;
    b.speed_mps = speed_mps;
    b.geoid_sep_m = 23.7;
    return b;
  };
}

sim::RovTrajectory circling_rov(double distance_m, double radius_m, double depth_m,
                                double period_s) {
  return [=](double t) {
    const double a = 2.0 * std::numbers::pi * t / period_s;
    // Descends at 0.5 m/s (a small ROV's vertical speed) to the survey depth.
    return sim::RovOffset{distance_m + radius_m * std::cos(a), radius_m * std::sin(a),
                          std::min(depth_m, 0.5 * t)};
  };
}

}  // namespace cavemap::test
