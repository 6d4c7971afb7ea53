#pragma once
// The localisation filter on a simulated survey, without devices or a daemon, for its benchmark
// and tests: a SurveyFeed's records (sim/world/survey_feed.hpp) through the pose estimator, the
// raw rays through the filter, and the tracks and maps measured against the survey's truth.
//
// As cavemapd does it: one pose pipeline for the whole survey; one filter per mounting span (the
// daemon restarts at a remount), each starting from the map served so far; the served map built
// from the corrected rays.

#include <cstdint>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "cavemap/mapping/localise/localiser.hpp"
#include "cavemap/mapping/map_config.hpp"
#include "cavemap/mapping/pose/pose_config.hpp"
#include "cavemap/sim/world/accuracy.hpp"
#include "cavemap/sim/world/survey_feed.hpp"

namespace cavemap::test {

// One ray as the pose estimator placed it, with the truth at its time.
struct PlacedPing {
  mapping::PlacedRay ray;
  mapping::pose::RovState state;
  mapping::BodyPose truth;       // the ROV's true pose at the ping's time
  mapping::PlacedRay truth_ray;  // the beam at the head's true pose (ideal-pose mapping)
  int span = 0;                  // the mounting span (one daemon run)
};

struct PlacedSurvey {
  std::vector<PlacedPing> pings;
  std::uint64_t unknown = 0;  // pings the estimator could not place
  double survey_s = 0.0;      // survey time covered
};

// The feed's records (rendering every ping: the slow part), optionally cached in `cache_dir`
// (a file per world, survey, seed and noise), through a PosePipeline with `pose`.
[[nodiscard]] PlacedSurvey place_survey(const sim::world::SurveyFeed& feed,
                                        const mapping::pose::PoseConfig& pose,
                                        const std::optional<std::filesystem::path>& cache_dir);

// The generated cavemapd configuration's pose and map sections for the feed's run at speed 1.
[[nodiscard]] mapping::pose::PoseConfig survey_pose_config(const sim::world::SurveyFeed& feed);
[[nodiscard]] mapping::MapConfig survey_map_config(const sim::world::SurveyFeed& feed);

struct TrackError {
  double rms_m = 0.0;  // horizontal position error, RMS over the pings
  double p95_m = 0.0;  // its 95th percentile
  double max_m = 0.0;
  double heading_rms_deg = 0.0;
  double vertical_rms_m = 0.0;
};
[[nodiscard]] TrackError track_error(const std::vector<mapping::BodyPose>& track,
                                     const std::vector<mapping::BodyPose>& truth);

struct LocaliseOutcome {
  TrackError raw, corrected;
  std::vector<mapping::BodyPose> corrected_track;
  std::vector<mapping::localise::LocaliserEstimate> estimates;
  std::unique_ptr<mapping::OctreeMap> corrected_map;  // the served map: corrected rays
  std::unique_ptr<mapping::OctreeMap> best_map;       // the last filter's best particle's
  double filter_seconds = 0.0;                        // thread CPU time in the filter
  double seconds_per_ping = 0.0;
  std::int64_t peak_map_bytes = 0;  // every map node alive at once (octree live counters)
  std::uint64_t pings = 0, weighed = 0, resamplings = 0;
  // The scan matcher's scans: completed, matched, matched across one direction only.
  std::uint64_t scans = 0, scans_matched = 0, scans_one_direction = 0;
};

struct LocaliseRunOptions {
  bool progress = false;  // a line every few thousand pings
  // Every ping at its true pose (the estimator's sigmas kept), so the raw track is the truth:
  // what the filter then moves is its own error. A filter that cannot hold a perfect pose
  // cannot correct a wrong one (docs/localisation.md, "Holding a perfect pose").
  bool from_truth = false;
};

// Runs the filter over the placed survey.
[[nodiscard]] LocaliseOutcome run_localiser(const PlacedSurvey& placed,
                                            const mapping::localise::LocaliseConfig& config,
                                            const mapping::MapConfig& map,
                                            const LocaliseRunOptions& options = {});

// Maps of the raw and the ideal-pose rays.
[[nodiscard]] std::unique_ptr<mapping::OctreeMap> map_of_raw(const PlacedSurvey& placed,
                                                             const mapping::MapConfig& map);
[[nodiscard]] std::unique_ptr<mapping::OctreeMap> map_of_truth(const PlacedSurvey& placed,
                                                               const mapping::MapConfig& map);

}  // namespace cavemap::test
