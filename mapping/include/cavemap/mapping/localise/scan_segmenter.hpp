#pragma once
// Where one scan of the head ends and the next begins (docs/localisation.md, "Scan matching"):
// a scan is complete when the head has turned `scan_turn_deg` in the ROV's frame since it began
// (the ROV's own turns do not count); a gap in the pings longer than `max_gap_s`, a change of
// scan plane (a remount) or more than `max_scan_pings` pings breaks it. The scan matcher and the
// scan graph cut the pings into scans with this one rule.

#include <cstdint>
#include <vector>

#include "cavemap/mapping/localise/localise_config.hpp"
#include "cavemap/mapping/placed_ray.hpp"
#include "cavemap/mapping/pose/rov_state.hpp"
#include "cavemap/mapping/vec3.hpp"

namespace cavemap::mapping::localise {

class ScanSegmenter {
 public:
  explicit ScanSegmenter(const ScanMatchConfig& config) : config_(config) {}

  struct Step {
    bool broke = false;      // the open scan ended unfinished before this ping: it starts anew
    bool completed = false;  // this ping completes the open scan (it is its last)
  };
  // The next ping, placed with `state`. After `completed` the next ping begins a new scan.
  Step add(const PlacedRay& ray, const pose::RovState& state);
  // Forgets the open scan (its caller ended it some other way): the next ping begins a new one.
  void reset();

 private:
  ScanMatchConfig config_;
  std::uint32_t pings_ = 0;
  std::int64_t last_t_ns_ = 0;
  double turned_deg_ = 0.0;
  Vec3 last_direction_, last_normal_;
};

// Whether a ping's scan plane is of the kind `which` names.
[[nodiscard]] bool plane_is_matched(MatchScans which, const PlacedRay& ray);

// Each ping's horizontal shift from the estimator's position onto a straight line fitted to the
// scan's positions (least squares in time): the ROV's steady motion over the scan is kept, the
// tether's fast errors (metres in a scan of the cave) are left out. Zero for fewer than two.
[[nodiscard]] std::vector<Vec3> scan_motion_offsets(const std::vector<pose::RovState>& scan);

}  // namespace cavemap::mapping::localise
