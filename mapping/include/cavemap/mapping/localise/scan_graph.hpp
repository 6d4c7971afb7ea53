#pragma once
// Offline correction of a whole dive by a pose graph of its scans (docs/localisation.md, "The
// scan graph"). The pings are cut into scans (scan_segmenter.hpp); each scan is held rigid, its
// pings on a straight line fitted to the estimator's positions over the scan. Every pair of
// scans near each other is matched (scan_match.hpp: the later scan's returns against the earlier
// scan's own map), which measures how far apart the two scans' errors are, along the directions
// the pair constrains. The scans' corrections are then the least-squares solution of
//
//   - the prior: the estimator's horizontal error, a first-order Gauss–Markov process (its sigma
//     at each scan, `horizontal_tau_s`), as a chain from scan to scan; and
//   - the pairs' measurements, each with the match's own information, down-weighted when it
//     disagrees with the rest (a Cauchy weight, iterated: a wrong match of a repeating wall);
//
// a linear system in the scans' x and y (depth and the compass stay the estimator's). A ping
// outside every scan (a transit, a broken scan) takes the correction interpolated in time
// between the scans on either side.
//
// Unlike the online methods (localiser.hpp), every scan is placed against every other, earlier
// and later, so the map's frame is the average of all the stations' errors, not the first
// scans'. Work is bounded: at most `max_pairs_per_scan` matches per scan, and the survey is
// solved in blocks of at most `max_scans` scans (a dense system of twice that many unknowns).

#include <cstddef>
#include <cstdint>
#include <vector>

#include "cavemap/mapping/localise/localise_config.hpp"
#include "cavemap/mapping/localise/pose_offset.hpp"
#include "cavemap/mapping/map_params.hpp"
#include "cavemap/mapping/placed_ray.hpp"
#include "cavemap/mapping/pose/rov_state.hpp"

namespace cavemap::mapping::localise {

struct ScanGraphReport {
  // Each scan node: its pings [begin, end) and the correction solved for it.
  struct Node {
    std::size_t begin = 0, end = 0;
    Vec3 correction;
  };
  // Each matched pair: the later scan's correction minus the earlier's, as the match measured
  // it, and the weight it ended with.
  struct Edge {
    std::size_t earlier = 0, later = 0;  // indices into nodes
    double dx = 0.0, dy = 0.0;
    int constrained_axes = 0;
    double weight = 0.0;
  };
  std::vector<Node> nodes;
  std::vector<Edge> edges;
  std::size_t scans = 0;          // completed scans: the graph's nodes
  std::size_t pairs_tried = 0;    // pairs of scans near enough to be matched
  std::size_t pairs_matched = 0;  // ... whose match constrained a direction
  std::size_t pairs_one_direction = 0;
  std::size_t pairs_down_weighted = 0;  // ... that ended with a weight below a half
  std::size_t blocks = 0;               // independent graphs solved
  std::size_t failed_solves = 0;        // ... whose system was not positive definite
};

// The correction of every ping (in order, the states the estimator placed them with), found
// from the whole survey.
// Deterministic: the same pings give the same corrections.
[[nodiscard]] std::vector<PoseOffset> solve_scan_graph(const std::vector<PlacedRay>& rays,
                                                       const std::vector<pose::RovState>& states,
                                                       const LocaliseConfig& config,
                                                       const MapParams& map_params,
                                                       ScanGraphReport* report = nullptr);

}  // namespace cavemap::mapping::localise
