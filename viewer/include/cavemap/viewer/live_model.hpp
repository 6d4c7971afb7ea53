#pragma once
// What the viewers show besides the map: the ROV's pose and track, the sonar's latest beams and
// the boat's GPS fix. Fed on the event loop (the pose estimator's placed rays, the bus's fixes);
// read there by the page, the Foxglove clients and the acquisition log's Foxglove channels.
//
// Everything is bounded: the track keeps a point per `track_step_m` of travel and thins itself
// to every other point when it reaches `max_track_points` (a new generation, so a viewer that
// holds the old one takes the whole track again); the beams are a ring of the last few.

#include <cstdint>
#include <deque>
#include <optional>
#include <vector>

#include "cavemap/mapping/placed_ray.hpp"
#include "cavemap/mapping/pose/rov_state.hpp"

namespace cavemap::viewer {

struct PoseSample {
  std::int64_t utc_ns = 0;
  mapping::pose::RovState state;
  std::optional<double> lat_deg, lon_deg;  // when the local frame's anchor is known
};

struct BeamSample {
  std::int64_t utc_ns = 0;
  mapping::Vec3 origin, direction, plane_normal;
  double range_m = 0;
  double sigma_m = 0;
  // The echo along the beam, at most kProfileBins values (each the strongest of its bins).
  std::vector<std::uint8_t> profile;
};
inline constexpr std::size_t kProfileBins = 64;

struct GpsSample {
  std::int64_t utc_ns = 0;
  double lat_deg = 0, lon_deg = 0, alt_m = 0;
  std::optional<double> hdop;
  int quality = 0;
};

class LiveModel {
 public:
  static constexpr std::size_t kMaxBeams = 64;

  explicit LiveModel(double track_step_m = 0.1, std::size_t max_track_points = 20000);

  void add_pose(const PoseSample& pose);
  void add_beam(const mapping::PlacedRay& ray);
  void add_fix(const GpsSample& fix);

  [[nodiscard]] const std::optional<PoseSample>& pose() const { return pose_; }
  [[nodiscard]] std::uint64_t poses_seen() const { return poses_seen_; }
  [[nodiscard]] const std::vector<mapping::Vec3>& track() const { return track_; }
  [[nodiscard]] std::uint64_t track_generation() const { return track_generation_; }
  // The last beams, oldest first, and how many were ever added (a reader's cursor).
  [[nodiscard]] const std::deque<BeamSample>& beams() const { return beams_; }
  [[nodiscard]] std::uint64_t beams_seen() const { return beams_seen_; }
  // The beams added after a reader's cursor (as many as the ring still holds).
  [[nodiscard]] std::vector<const BeamSample*> beams_since(std::uint64_t cursor) const;
  [[nodiscard]] const std::optional<GpsSample>& fix() const { return fix_; }
  [[nodiscard]] std::uint64_t fixes_seen() const { return fixes_seen_; }

 private:
  double track_step_m_;
  std::size_t max_track_points_;
  std::optional<PoseSample> pose_;
  std::uint64_t poses_seen_ = 0;
  std::vector<mapping::Vec3> track_;
  std::uint64_t track_generation_ = 1;
  std::deque<BeamSample> beams_;
  std::uint64_t beams_seen_ = 0;
  std::optional<GpsSample> fix_;
  std::uint64_t fixes_seen_ = 0;
};

}  // namespace cavemap::viewer
