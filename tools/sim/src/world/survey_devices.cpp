#include "cavemap/sim/world/survey_devices.hpp"

#include <cmath>
#include <numbers>
#include <utility>

#include <GeographicLib/LocalCartesian.hpp>

namespace cavemap::sim::world {

BoatTrajectory boat_trajectory(std::shared_ptr<const Survey> survey, GeoPoint anchor) {
  const GeographicLib::LocalCartesian frame(anchor.lat_deg, anchor.lon_deg, anchor.height_m);
  return [survey = std::move(survey), frame](double t) {
    const Vec3 p = survey->boat_at(t);
    BoatState b;
    double h = 0.0;
    frame.Reverse(p.x, p.y, p.z, b.lat_deg, b.lon_deg, h);
    b.alt_msl_m = h;  // the anchor's height is taken as above the geoid (separation 0)
    b.geoid_sep_m = 0.0;
    b.heading_deg = survey->boat_heading_at(t);
    // Course and speed over ground from the drift, over one second.
    const Vec3 v = (survey->boat_at(t + 0.5) - survey->boat_at(t - 0.5));
    b.speed_mps = std::hypot(v.x, v.y);
    const double course = std::atan2(v.x, v.y) * 180.0 / std::numbers::pi;
    b.course_deg = course < 0.0 ? course + 360.0 : course;
    return b;
  };
}

RovTrajectory rov_trajectory(std::shared_ptr<const Survey> survey) {
  return [survey = std::move(survey)](double t) {
    const SurveyState s = survey->at(t);
    const Vec3 d = s.rov.position - s.boat;
    return RovOffset{d.y, d.x, -d.z};
  };
}

}  // namespace cavemap::sim::world
