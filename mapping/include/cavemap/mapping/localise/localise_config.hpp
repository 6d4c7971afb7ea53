#pragma once
// The `localise` section of cavemapd.json (docs/config.md, docs/localisation.md): the particle
// filter that corrects the pose estimator's ROV pose against the map (`cavemap map --localise`).
//
// Units are in the key names (_m metres, _s seconds, _deg degrees). Every default is documented
// in docs/config.md; docs/localisation.md says what each one does to the filter.

#include <cstddef>
#include <cstdint>

#include "cavemap/mapping/localise/ping_likelihood.hpp"
#include "cavemap/mapping/localise/scan_match.hpp"
#include "cavemap/mapping/pose/rov_state.hpp"

#include "cavemap/protocol/common/config_keys.hpp"

namespace cavemap::mapping::localise {

// Which pings weigh the particles (all of them still build the particles' maps).
enum class MatchScans : std::uint8_t {
  all,
  horizontal,  // pings of a horizontal scan plane (a horizontal head)
  vertical,    // pings of a vertical scan plane (cross-sections, fore-aft profiles)
  none,        // none: the filter only predicts (its corrected pose is the prior's)
};

// How the correction is found: the particle filter, a match of each completed scan against the
// map of the earlier scans (scan_match.hpp), or a Kalman filter that corrects the position ping
// by ping against one map (localiser_kalman.cpp). The last two keep one map.
enum class LocaliseMethod : std::uint8_t { particles, scan_match, kalman, scan_graph, count_ };

// The Kalman filter's settings beyond the prior it shares with the particle filter
// (horizontal_tau_s, sigma_scale, the floors). Its own measurement settings: the defaults are
// the best of those tried on the simulated surveys (docs/localisation.md, "The Kalman filter").
struct KalmanConfig {
  // A return's spread about the map's surface, and the weight of one ping: the measurement's
  // variance is range_sigma_m² / measurement_weight, because neighbouring pings share the map's
  // errors and are not independent measurements.
  double range_sigma_m = 0.15;
  double measurement_weight = 0.05;
  // A return further from the map's surface than this many sigmas of the predicted range (the
  // position's uncertainty along the beam and the measurement's own) is not the surface the map
  // expects (a ghost, a wall the map has not seen): it does not correct the position.
  double gate_sigmas = 1.0;
  // The surface the map expects: the first cell at least this likely occupied, on any of this
  // many sub-rays spread over the beam's vertical width (a return comes from the nearest surface
  // anywhere in the fan).
  double occupied_p = 0.7;
  int out_of_plane_rays = 5;
  // ... and the wall lies this many cells beyond where that first cell begins: the march stops
  // at the cell's near side, and the fan model's first occupied cell begins about a cell before
  // the return's range (measured: with a perfect pose the filter walked 0.24 m off in the unit
  // tests' room at 0, under 0.1 m at 1).
  double surface_offset_cells = 1.0;
  // How the expected range changes when the ROV moves is measured in the map by moving the beam
  // this far to either side, across it and along it.
  double lateral_step_m = 0.3;
  // A wall met more obliquely than this changes the range by more than tan(this) a metre of
  // sideways motion: the range says too little about the position for its errors.
  double max_incidence_deg = 75.0;
  friend bool operator==(const KalmanConfig&, const KalmanConfig&) = default;
};

// The scan matcher's settings beyond the match itself.
struct ScanMatchConfig {
  ScanMatchParams match;
  // A scan is complete when the head has turned this far (in the ROV's frame) since it began.
  double scan_turn_deg = 360.0;
  // The correction a match finds is reached over about this long (exponential), so the pose and
  // the map do not jump.
  double correction_smoothing_s = 2.0;
  // A scan still incomplete after this many pings, or broken by a gap in the pings longer than
  // max_gap_s or a change of scan plane, joins the map unmatched.
  std::uint32_t max_scan_pings = 1000;
  double max_gap_s = 5.0;
  // Where a scan's pings are placed for the match and the map: on a straight line fitted to the
  // estimator's positions over the scan (the ROV's steady motion kept, the tether's fast errors,
  // metres in a scan of the cave, left out), or at each ping's own estimated position.
  bool fit_scan_motion = true;
  friend bool operator==(const ScanMatchConfig&, const ScanMatchConfig&) = default;
};

// The scan graph's settings (offline only, scan_graph.hpp): the scans are cut and matched with
// the scan matcher's settings (`scan_match`), each pair without its correction gate.
struct ScanGraphConfig {
  // A scan is matched against the earlier scans whose centres are within this distance and
  // whose returns' bounds overlap its own, the nearest this many.
  double max_pair_distance_m = 20.0;
  // Which scans become nodes: a horizontal scan fixes x and y where a cross-section fixes one
  // direction, and in the pool the cross-sections' matches were wrong by up to 0.7 m.
  MatchScans planes = MatchScans::horizontal;
  std::uint32_t max_pairs_per_scan = 8;
  // A scan's returns are matched against another's returns drawn on this far either side of its
  // scan plane.
  double band_m = 1.0;
  // A pair further from the solution than this many of its match's sigmas counts for less and
  // less (a Cauchy weight), re-solved this many times.
  double robust_sigmas = 3.0;
  int robust_iterations = 8;
  // The survey is solved in independent blocks of at most this many scans: a dense system of
  // twice as many unknowns, solved once per robust iteration (1000 scans: 32 MB, about a second
  // each; 1000 scans are four hours of a 16 s scan).
  std::uint32_t max_scans = 1000;
  // Each scan's pings on a straight line fitted to its positions (as the scan matcher's
  // fit_scan_motion), or each at its own estimate. Off: with the line the pool's track and both
  // worlds' maps came out worse (docs/localisation.md, "The scan graph").
  bool fit_scan_motion = false;
  friend bool operator==(const ScanGraphConfig&, const ScanGraphConfig&) = default;
};

// cavemapd's live stage (docs/localisation.md, "Live, in cavemapd"). Off by default: the filter
// does not yet correct the pose better than the pose estimator alone.
struct LiveLocaliseConfig {
  bool enabled = false;
  // When the ping the filter takes next has waited longer than this, and this long afterwards
  // it is still behind with no fewer pings waiting, the filter halves its particles ...
  double max_lag_s = 2.0;
  // ... and below this many it switches off: rays go on to the map at the last correction,
  // relaxing to zero as its prior does.
  std::uint32_t min_particles = 10;
  friend bool operator==(const LiveLocaliseConfig&, const LiveLocaliseConfig&) = default;
};

struct LocaliseConfig {
  LocaliseMethod method = LocaliseMethod::particles;
  ScanMatchConfig scan_match;
  ScanGraphConfig scan_graph;
  KalmanConfig kalman;
  std::uint32_t particles = 100;
  double resample_threshold = 0.5;  // resample when N_eff falls below this share of N ...
  // ... and at least this many pings have weighed the particles since the last resampling. A
  // ping constrains the pose along its beam only: resampled ping by ping, the particles are
  // culled to what one direction says and regrown by the process noise; a scan's worth of
  // pings (a turn of the head) lets the weights see every direction before any is culled.
  std::uint32_t resample_min_pings = 0;
  // A ping joins the particles' maps this many pings after it weighed them. Neighbouring pings of
  // a scan overlap (a 3° beam stepped 1.8°): weighed against a map that holds the pings just
  // before it, a ping agrees with whatever pose drew them, and the filter rewards a particle for
  // agreeing with itself. Delayed by a turn of the head, a ping is weighed against the earlier
  // scans only.
  std::uint32_t map_delay_pings = 0;
  std::uint64_t seed = 1;
  // The correction's prior: each axis a first-order Gauss–Markov process whose stationary
  // sigma is the pose estimator's own (times sigma_scale, at least the floor) and whose
  // correlation time is this. A long time trusts the map to hold a correction; a short one
  // follows fast estimator errors (a tether's) but lets the particles spread faster.
  double horizontal_tau_s = 60.0;
  double vertical_tau_s = 60.0;
  // The compass's error is a slowly changing bias (deviation with heading and place), not noise:
  // over a scan its change is a small part of its sigma. A short time lets the heading offset
  // random-walk by its whole sigma every few scans, and ten particles wandered 2.5° (pool) to
  // 5° (cave) RMS against a compass good to 0.2° (docs/localisation.md, "Figures").
  double heading_tau_s = 3600.0;
  // The ROV's motion between pings is the pose estimator's, smoothed over about this long
  // (Brown's double exponential smoothing, which follows a steady motion without lag): a
  // tether's fast errors are not the ROV moving. 0: the raw motion.
  double motion_smoothing_s = 0.0;
  double sigma_scale = 1.0;
  double min_horizontal_sigma_m = 0.05;
  double min_vertical_sigma_m = 0.02;
  double min_heading_sigma_deg = 0.2;
  // Each ping's log-likelihood is multiplied by this before it weighs the particles: pings are
  // not independent (their errors are the map's, shared by neighbouring pings), and a weight of
  // 1 would make the filter overconfident.
  double likelihood_weight = 0.5;
  MatchScans match = MatchScans::all;
  PingLikelihoodParams likelihood;
  LiveLocaliseConfig live;
  friend bool operator==(const LocaliseConfig&, const LocaliseConfig&) = default;
};

// Reads the section (node.finish() included). Throws protocol::ConfigError naming the key, e.g.
// "localise.particles: 0 is out of range (1..100000)".
[[nodiscard]] LocaliseConfig parse_localise_config(protocol::ConfigNode& node);
// The section's keys and defaults ("likelihood.free_p"), for the docs and sample check.
[[nodiscard]] protocol::KeyDefaults localise_defaults();

// The correction's prior at a ping: the pose estimator's own sigmas times sigma_scale, never
// below the floors. One rule for every method.
struct PriorSigmas {
  double horizontal_m, vertical_m, heading_deg;
};
[[nodiscard]] PriorSigmas prior_sigmas(const LocaliseConfig& config, const pose::RovState& s);

}  // namespace cavemap::mapping::localise
