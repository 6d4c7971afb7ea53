// The thesis's surveys (§3.2, §3.3) in the two worlds, and the named surveys `cavemap sim`
// offers.
#include <algorithm>
#include <cmath>
#include <utility>

#include "cavemap/sim/world/cave_world.hpp"
#include "cavemap/sim/world/pool_world.hpp"
#include "cavemap/sim/world/survey.hpp"
#include "survey_builder.hpp"

namespace cavemap::sim::world {
namespace {

// The head sits on top of the vehicle, a little forward of its reference point.
protocol::SonarMounting mounting(protocol::SonarOrientation o) {
  protocol::SonarMounting m;
  m.orientation = o;
  m.offset_forward_m = 0.1;
  m.offset_down_m = -0.15;
  return m;
}

// At the surface: the ROV floats with its reference point this far down.
constexpr double kFloatDepth = 0.1;

}  // namespace

SurveyMotion PoolSurveyOptions::pool_motion() {
  SurveyMotion m;
  m.boat_drift_m = 0.0;  // the base station stands on the deck
  m.boat_swing_deg = 0.0;
  m.boat_heading_deg = 0.0;
  m.gps_mean_gap_s = 0.0;  // open sky, no dropouts
  // "the smart tether was not available for use during pool trials ... mock smart tether
  // data was generated": a small, constant error.
  m.tether_sigma_m = 0.1;
  m.tether_growth = 0.0;
  m.transit_clearance_m = 1.0;
  return m;
}

Survey pool_survey(const PoolWorld& world, const PoolSurveyOptions& o) {
  const SurveyMotion& m = o.motion;
  const double floor = world.floor_z(o.line_y_m);
  const double land_z = floor + m.rov_height_m;
  const double transit_z = floor + m.transit_clearance_m;
  const double mid_x = world.options().width_m / 2.0;
  const Vec3 entry{o.base.x, o.base.y - 2.5, -kFloatDepth};  // in the water below the base
  Survey::Builder b("pool", m, entry, o.line_heading_deg,
                    mounting(protocol::SonarOrientation::horizontal), o.base);
  b.hold(m.surface_s, SurveyPhase::surface, -1);

  const auto scan_set = [&](const char* set, int count) {
    for (int i = 0; i < count; ++i) {
      const double x = mid_x + (i - (count - 1) / 2.0) * o.spacing_m;
      const int st = b.next_station();
      b.move_to({x, o.line_y_m, transit_z}, i == 0 ? SurveyPhase::descend : SurveyPhase::transit,
                st);
      b.turn_to(o.line_heading_deg, st);
      b.move_to({x, o.line_y_m, land_z}, SurveyPhase::land, st, false, true);
      Station s;
      s.set = set;
      s.index_in_set = i;
      s.landed = true;  // "with the ROV stationary on the bottom"
      b.scan(std::move(s), false);
      b.move_to({x, o.line_y_m, transit_z}, SurveyPhase::lift, st, false);
    }
  };
  if (o.horizontal_stations > 0) scan_set("horizontal", o.horizontal_stations);
  if (o.horizontal_stations > 0 && o.vertical_stations > 0) {
    // Back to the base to turn the head: "the sonar head was rotated so that it collected data
    // from a plane perpendicular to the water's surface".
    b.move_to(entry, SurveyPhase::ascend, -1);
    b.set_mounting(mounting(protocol::SonarOrientation::vertical_athwartships));
    b.hold(m.remount_s, SurveyPhase::remount, -1);
  } else if (o.vertical_stations > 0) {
    b.set_mounting(mounting(protocol::SonarOrientation::vertical_athwartships));
  }
  if (o.vertical_stations > 0) scan_set("vertical", o.vertical_stations);
  b.move_to(entry, SurveyPhase::ascend, -1);
  b.hold(m.surface_s, SurveyPhase::surface, -1);
  return b.finish();
}

Survey cave_survey(const CaveWorld& world, const CaveSurveyOptions& o) {
  const SurveyMotion& m = o.motion;
  const Vec3 boat = world.at(o.boat_s_m).centre;
  const double mouth_heading = world.options().mouth_heading_deg;
  const Vec3 entry{boat.x, boat.y, -kFloatDepth};
  Survey::Builder b("cave", m, entry, mouth_heading,
                    mounting(protocol::SonarOrientation::horizontal), boat);
  b.hold(m.surface_s, SurveyPhase::surface, -1);

  // Landing: on whatever lies below the centre line (rubble included), resting on the highest
  // point under the vehicle's footprint (its centre and four points 0.2 m around it).
  const auto landing_z = [&](double s) {
    const Vec3 c = world.at(s).centre;
    double top = world.floor_z(s, 0.0);
    for (const auto& [dx, dy] :
         {std::pair{0.0, 0.0}, {0.2, 0.0}, {-0.2, 0.0}, {0.0, 0.2}, {0.0, -0.2}}) {
      const Vec3 probe{c.x + dx, c.y + dy, world.floor_z(s, 0.0) + 4.0};
      if (const auto hit = world.cast(probe, {0.0, 0.0, -1.0}, 10.0)) {
        top = std::max(top, hit->point.z);
      }
    }
    return top + m.rov_height_m;
  };
  const auto point = [&](double s, double z) {
    const Vec3 c = world.at(s).centre;
    return Vec3{c.x, c.y, z};
  };
  // Along the centre line in chords of at most 8 m (off the bend's arc by 8^2 / 8R, 0.12 m).
  double here_s = o.boat_s_m;
  const auto travel = [&](double to_s, double z, SurveyPhase phase, int station) {
    const double span = to_s - here_s;
    const int pieces = std::max(1, static_cast<int>(std::ceil(std::abs(span) / 8.0)));
    for (int k = 1; k <= pieces; ++k) {
      b.move_to(point(here_s + span * k / pieces, z), phase, station);
    }
    here_s = to_s;
  };
  // Inside the cave, between sets, the ROV keeps to mid-water.
  constexpr double kCruiseDepth = 8.0;
  const auto enter = [&](double s, int station) {
    b.move_to(point(std::max(here_s, -3.0), -kCruiseDepth), SurveyPhase::descend, station);
    here_s = std::max(here_s, -3.0);
    travel(s, -kCruiseDepth, SurveyPhase::transit, station);
  };
  const auto leave = [&]() {
    travel(-3.0, -kCruiseDepth, SurveyPhase::transit, -1);
    b.move_to(entry, SurveyPhase::ascend, -1);
    here_s = o.boat_s_m;
  };
  const auto cycle = [](const std::vector<double>& v, int i) {
    return v.empty() ? 8.0 : v[static_cast<std::size_t>(i) % v.size()];
  };

  if (o.horizontal_landed && o.horizontal_stations > 0) {
    for (int i = 0; i < o.horizontal_stations; ++i) {
      const double s = o.horizontal_first_s_m + i * o.horizontal_spacing_m;
      const int st = b.next_station();
      const double land = landing_z(s);
      const double above = world.floor_z(s, 0.0) + m.transit_clearance_m + 1.0;
      if (i == 0) {
        enter(s, st);
        b.move_to(point(s, above), SurveyPhase::descend, st, false);
      } else {
        travel(s, above, SurveyPhase::transit, st);
      }
      b.turn_to(world.at(s).heading_deg, st);
      b.move_to(point(s, land), SurveyPhase::land, st, false, true);
      Station station;
      station.set = "horizontal-landed";
      station.index_in_set = i;
      station.landed = true;
      b.scan(std::move(station), false);
      b.move_to(point(s, above), SurveyPhase::lift, st, false);
    }
    b.move_to(point(here_s, -kCruiseDepth), SurveyPhase::transit, -1, false);
  }
  if (o.horizontal_hover && o.horizontal_stations > 0) {
    for (int i = 0; i < o.horizontal_stations; ++i) {
      const double s = o.horizontal_first_s_m + i * o.horizontal_spacing_m;
      const int st = b.next_station();
      if (here_s == o.boat_s_m) enter(s, st);
      travel(s, -kCruiseDepth, SurveyPhase::transit, st);
      b.move_to(point(s, -cycle(o.hover_depths_m, i)), SurveyPhase::transit, st, false);
      b.turn_to(world.at(s).heading_deg, st);
      Station station;
      station.set = "horizontal-hover";
      station.index_in_set = i;
      b.scan(std::move(station), true);
      b.move_to(point(s, -kCruiseDepth), SurveyPhase::transit, st, false);
    }
  }
  const bool any_vertical = (o.vertical_1 || o.vertical_2) && o.vertical_stations > 0;
  if (any_vertical) {
    if (here_s != o.boat_s_m) leave();
    b.set_mounting(mounting(protocol::SonarOrientation::vertical_athwartships));
    if (b.next_station() > 0) b.hold(m.remount_s, SurveyPhase::remount, -1);
  }
  const auto vertical_set = [&](const char* set, double first, const std::vector<double>& depths) {
    for (int i = 0; i < o.vertical_stations; ++i) {
      const double s = first + i * o.vertical_spacing_m;
      if (s > world.options().length_m - 1.0) break;
      const int st = b.next_station();
      if (here_s == o.boat_s_m) enter(s, st);
      travel(s, -kCruiseDepth, SurveyPhase::transit, st);
      b.move_to(point(s, -cycle(depths, i)), SurveyPhase::transit, st, false);
      b.turn_to(world.at(s).heading_deg, st);  // "facing approximately along the cave"
      Station station;
      station.set = set;
      station.index_in_set = i;
      b.scan(std::move(station), true);
      b.move_to(point(s, -kCruiseDepth), SurveyPhase::transit, st, false);
    }
  };
  if (o.vertical_1 && o.vertical_stations > 0) {
    vertical_set("vertical-1", o.vertical_first_s_m, o.vertical_depths_1_m);
  }
  if (o.vertical_2 && o.vertical_stations > 0) {
    vertical_set("vertical-2", o.vertical_first_s_m + o.vertical_offset_2_m, o.vertical_depths_2_m);
  }
  if (here_s != o.boat_s_m) leave();
  b.hold(m.surface_s, SurveyPhase::surface, -1);
  return b.finish();
}

std::vector<std::string> survey_names(const World& world) {
  if (dynamic_cast<const PoolWorld*>(&world) != nullptr) {
    return {"full", "horizontal", "vertical", "short"};
  }
  if (dynamic_cast<const CaveWorld*>(&world) != nullptr) {
    return {"full", "landed", "hover", "vertical", "short"};
  }
  return {};
}

std::optional<Survey> named_survey(const World& world, std::string_view name, std::uint64_t seed) {
  if (const auto* pool = dynamic_cast<const PoolWorld*>(&world)) {
    PoolSurveyOptions o;
    o.motion.seed = seed;
    if (name == "horizontal") {
      o.vertical_stations = 0;
    } else if (name == "vertical") {
      o.horizontal_stations = 0;
    } else if (name == "short") {
      o.horizontal_stations = 2;
      o.vertical_stations = 2;
      o.motion.scan_s = 16.0;  // one full turn
      o.motion.remount_s = 20.0;
    } else if (name != "full") {
      return std::nullopt;
    }
    return pool_survey(*pool, o);
  }
  if (const auto* cave = dynamic_cast<const CaveWorld*>(&world)) {
    CaveSurveyOptions o;
    o.motion.seed = seed;
    if (name == "landed") {
      o.horizontal_hover = o.vertical_1 = o.vertical_2 = false;
    } else if (name == "hover") {
      o.horizontal_landed = o.vertical_1 = o.vertical_2 = false;
    } else if (name == "vertical") {
      o.horizontal_landed = o.horizontal_hover = false;
    } else if (name == "short") {
      o.horizontal_hover = o.vertical_2 = false;
      o.horizontal_stations = 3;
      o.horizontal_spacing_m = 10.0;
      o.vertical_stations = 4;
      o.vertical_spacing_m = 6.0;
      o.motion.scan_s = 16.0;
      o.motion.remount_s = 20.0;
    } else if (name != "full") {
      return std::nullopt;
    }
    return cave_survey(*cave, o);
  }
  return std::nullopt;
}

}  // namespace cavemap::sim::world
