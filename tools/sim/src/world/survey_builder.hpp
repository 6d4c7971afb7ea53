#pragma once
// Builds a survey's timeline leg by leg, keeping the ROV's pose continuous between legs.

#include <string>

#include "cavemap/sim/world/survey.hpp"

namespace cavemap::sim::world {

class Survey::Builder {
 public:
  Builder(std::string name, SurveyMotion motion, Vec3 start, double heading_deg,
          protocol::SonarMounting mounting, Vec3 boat_anchor);

  // Stays put (phase: settle, scan, surface, remount).
  void hold(double seconds, SurveyPhase phase, int station, bool landed = false,
            bool wobble = false);
  // Turns on the spot at the peak turn rate.
  void turn_to(double heading_deg, int station);
  // A straight move; first turns to face it if face_travel and it goes anywhere horizontally.
  void move_to(Vec3 target, SurveyPhase phase, int station, bool face_travel = true,
               bool landed_at_end = false);
  // Settles, then scans here; returns the station's index.
  int scan(Station station, bool wobble);
  // Takes effect from the next leg (only while the ROV is at the surface, by the survey's
  // own rules).
  void set_mounting(const protocol::SonarMounting& m) { mounting_ = m; }

  [[nodiscard]] Vec3 position() const { return pos_; }
  [[nodiscard]] double heading() const { return heading_; }
  [[nodiscard]] int next_station() const { return static_cast<int>(survey_.stations_.size()); }
  [[nodiscard]] Survey finish();

 private:
  void push(double seconds, SurveyPhase phase, int station, Vec3 to, double heading_to, bool landed,
            bool wobble);

  Survey survey_;
  double t_ = 0.0;
  Vec3 pos_;
  double heading_ = 0.0;
  protocol::SonarMounting mounting_;
};

}  // namespace cavemap::sim::world
