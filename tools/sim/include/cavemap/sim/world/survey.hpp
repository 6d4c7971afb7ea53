#pragma once
// Survey trajectories: the ROV's path through a world as a function of time, after the
// thesis's field work (§3.2, §3.3), and everything the device simulators need from it.
//
// A survey is a timeline of legs: holds (scanning at a station, settling after landing,
// remounting the head at the surface), straight moves (transits, descents, landings, lifts;
// a minimum-jerk profile, so velocity is continuous and zero at both ends) and turns on the
// spot. Stations are where the ROV scans: "at each scan location, sonar data was collected for
// at least one full rotation of the sonar head", parked on the bottom or hovering.
//
// At any time t it answers (SurveyState): the ROV's position, heading and depth, the sonar's
// mounting, the phase and station, the boat's position and heading (drifting), whether the
// boat's GPS has a fix (dropouts), and the smart tether's error (growing with the tether paid
// out). The device simulators (sonar head, ROV telemetry, tether, GPS) each read what they
// report from it, so they agree with each other and with the world.
//
// Everything is deterministic for the seed; `at(t)` is a pure function of t.

#include <cstddef>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "cavemap/mapping/head_geometry.hpp"
#include "cavemap/protocol/common/enum_names.hpp"
#include "cavemap/protocol/records/sonar.hpp"
#include "cavemap/sim/world/world.hpp"

namespace cavemap::sim::world {

class PoolWorld;
class CaveWorld;

enum class SurveyPhase : std::uint8_t {
  surface,  // at the surface by the boat (start and end)
  remount,  // at the surface: the head is being turned to its other mounting
  descend,  // going down to the first station of a set
  ascend,   // going up to the surface
  transit,  // moving between stations
  turn,     // turning on the spot
  land,     // settling onto the bottom
  lift,     // lifting off it
  settle,   // still, at a station, before scanning
  scan,     // still (landed) or hovering, at a station: the head sweeps
  count_,
};
inline constexpr EnumNames<SurveyPhase, 10> kSurveyPhaseNames{{{
    {SurveyPhase::surface, "surface"},
    {SurveyPhase::remount, "remount"},
    {SurveyPhase::descend, "descend"},
    {SurveyPhase::ascend, "ascend"},
    {SurveyPhase::transit, "transit"},
    {SurveyPhase::turn, "turn"},
    {SurveyPhase::land, "land"},
    {SurveyPhase::lift, "lift"},
    {SurveyPhase::settle, "settle"},
    {SurveyPhase::scan, "scan"},
}}};
static_assert(
    kSurveyPhaseNames.names_each_value_once(static_cast<std::size_t>(SurveyPhase::count_)));
[[nodiscard]] std::string_view to_string(SurveyPhase p);

struct Station {
  int index = 0;    // in the survey
  std::string set;  // "horizontal", "vertical", "horizontal-landed", ...
  int index_in_set = 0;
  Vec3 position;  // the ROV while it scans
  double heading_deg = 0.0;
  bool landed = false;
  protocol::SonarMounting mounting;
  double scan_start_s = 0.0;
  double scan_end_s = 0.0;
};

struct TimeWindow {
  double start_s = 0.0;
  double end_s = 0.0;
  [[nodiscard]] bool contains(double t) const { return t >= start_s && t < end_s; }
};

struct SurveyState {
  double t_s = 0.0;
  mapping::BodyPose rov;  // position (reference point), heading, pitch and roll (level: 0)
  double depth_m = 0.0;   // below the surface (= -rov.position.z)
  Vec3 velocity;          // m/s, local frame
  protocol::SonarMounting mounting;
  SurveyPhase phase = SurveyPhase::surface;
  int station = -1;  // the station being scanned, approached or left; -1 none
  bool scanning = false;
  bool landed = false;
  Vec3 boat;  // the boat's GPS antenna, z = 0
  double boat_heading_deg = 0.0;
  bool gps_valid = true;
  double tether_length_m = 0.0;  // paid out, boat to ROV
  double tether_sigma_m = 0.0;   // 1-sigma error of a tether position fix now
  Vec3 tether_error;             // this survey's error, to add to the true boat-to-ROV offset
                                 // (smooth in time, about tether_sigma_m per axis)
};

// How the ROV, the boat, the GPS and the tether behave; the defaults are the cave's.
struct SurveyMotion {
  double transit_speed_mps = 0.3;   // peak, horizontal (a VideoRay Pro III crawling a survey)
  double vertical_speed_mps = 0.2;  // peak
  double turn_rate_dps = 20.0;      // peak
  double scan_s = 32.0;             // two full turns of a head at 1.8 degrees and 12.8 pings/s
                                    // (docs/protocols/seanet.md §12): "at least one full rotation"
  double settle_s = 3.0;
  double remount_s = 180.0;
  double surface_s = 10.0;
  double hover_wobble_m = 0.15;      // a hovering ROV is never quite still ...
  double hover_wobble_deg = 3.0;     // ... (the thesis assumed it was; cavemap must not)
  double rov_height_m = 0.15;        // the reference point above the bottom when landed
  double transit_clearance_m = 2.0;  // above the bottom between landed stations
  // The boat drifts around its anchor point (thesis §4.2: "the boat was able to drift around
  // freely"): a smooth wander of about this radius, and a swinging heading.
  double boat_drift_m = 6.0;
  double boat_heading_deg = 350.0;
  double boat_swing_deg = 25.0;
  // GPS dropouts ("at other times, the GPS receiver on the boat was not able to get a good
  // signal"): exponential gaps and durations; mean_gap 0 disables them.
  double gps_mean_gap_s = 400.0;
  double gps_mean_dropout_s = 45.0;
  std::vector<TimeWindow> gps_extra_dropouts;  // added as given
  // The smart tether: "accurate to 1.5 meters" (KCF, thesis §3.1) over its sensored 30 m; the
  // 80 m extension has no sensors, so the error grows with what is paid out beyond.
  double tether_sigma_m = 1.5;
  double tether_sensored_m = 30.0;
  double tether_growth = 0.05;  // extra sigma per metre of tether beyond the sensored length
  double tether_slack = 1.1;    // paid out / straight-line distance
  std::uint64_t seed = 1;
};

struct PoolSurveyOptions {
  SurveyMotion motion = pool_motion();
  int horizontal_stations = 8;  // thesis §3.3.1: "8 horizontal scans and 7 vertical scans"
  int vertical_stations = 7;
  double spacing_m = 2.7;          // "approximately 2.7 m apart along the deep end"
  double line_y_m = 45.0;          // the station line, across the deep end, 5 m from its wall
  double line_heading_deg = 90.0;  // the ROV faces along the line (east)
  Vec3 base{12.5, 51.0, 0.0};      // the base station on the deck by the deep end
  [[nodiscard]] static SurveyMotion pool_motion();
};

struct CaveSurveyOptions {
  SurveyMotion motion;
  // Thesis §3.3.2: "4 sets of scans ... The first set of horizontal scans was taken with the
  // ROV landed on the bottom of the cave; the second set was taken while hovering at a depth
  // of between 5 and 10 meters. The vertical scans were taken at a variety of depths, but all
  // were taken with the ROV facing approximately along the length of the cave."
  double horizontal_first_s_m = 6.0;  // distances along the cave
  double horizontal_spacing_m = 8.0;
  int horizontal_stations = 7;
  std::vector<double> hover_depths_m{6.0, 9.0};  // cycled over the hovering stations
  double vertical_first_s_m = 4.0;
  double vertical_spacing_m = 4.0;
  int vertical_stations = 14;
  std::vector<double> vertical_depths_1_m{8.0};
  std::vector<double> vertical_depths_2_m{12.0, 15.0, 10.0};
  double vertical_offset_2_m = 2.0;  // the second vertical set sits between the first's
  double boat_s_m = -12.0;           // the boat's anchor point, outside the mouth
  bool horizontal_landed = true, horizontal_hover = true, vertical_1 = true, vertical_2 = true;
};

class Survey {
 public:
  [[nodiscard]] const std::string& name() const { return name_; }
  [[nodiscard]] double duration_s() const { return legs_.empty() ? 0.0 : legs_.back().t1; }
  // The state at t (clamped to [0, duration]). Legs are half-open, [start, end): at the
  // instant one ends the next has begun (a scan starts at scan_start_s and is over at
  // scan_end_s).
  [[nodiscard]] SurveyState at(double t_s) const;
  [[nodiscard]] const std::vector<Station>& stations() const { return stations_; }
  [[nodiscard]] const std::vector<TimeWindow>& gps_dropouts() const { return dropouts_; }
  [[nodiscard]] bool gps_valid(double t_s) const;
  [[nodiscard]] Vec3 boat_at(double t_s) const;
  [[nodiscard]] double boat_heading_at(double t_s) const;
  [[nodiscard]] const SurveyMotion& motion() const { return motion_; }
  // The transducer and its axes at t (head_frame of the state's pose and mounting).
  [[nodiscard]] mapping::HeadFrame head_at(double t_s) const;

  class Builder;

 private:
  struct Leg {
    double t0 = 0.0, t1 = 0.0;
    SurveyPhase phase = SurveyPhase::surface;
    int station = -1;
    Vec3 from, to;
    double heading_from = 0.0, heading_to = 0.0;
    protocol::SonarMounting mounting;
    bool landed = false;
    bool wobble = false;
  };
  std::string name_;
  SurveyMotion motion_;
  Vec3 boat_anchor_;
  std::vector<Leg> legs_;
  std::vector<Station> stations_;
  std::vector<TimeWindow> dropouts_;
};

[[nodiscard]] Survey pool_survey(const PoolWorld& world, const PoolSurveyOptions& options = {});
[[nodiscard]] Survey cave_survey(const CaveWorld& world, const CaveSurveyOptions& options = {});

// The named surveys `cavemap sim --survey NAME` offers for a world: "full" (the thesis's), and
// "short" (a few stations of each kind, for CI), plus one per set ("horizontal", "vertical";
// in the cave "landed", "hover", "vertical"). nullopt: no such survey for that world.
[[nodiscard]] std::vector<std::string> survey_names(const World& world);
[[nodiscard]] std::optional<Survey> named_survey(const World& world, std::string_view name,
                                                 std::uint64_t seed = 1);

}  // namespace cavemap::sim::world
