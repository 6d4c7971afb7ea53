#pragma once
// Localisation against the map: a Rao-Blackwellised particle filter (docs/localisation.md).
//
// Each particle is a hypothesis of the pose estimator's error (a PoseOffset: a shift of the
// ROV's reference point in x, y, z and a turn of its heading) together with the map that
// hypothesis builds: the octree's O(1) copy, so resampling copies maps for nothing and divergent
// lineages share every brick they have in common. Per ping, in this order:
//
//   1. predict: every offset follows its prior, a first-order Gauss–Markov process whose
//      stationary sigma is the pose estimator's own sigma at the ping (so depth and compass,
//      whose sigmas are small, stay strong priors, and the GPS and tether's metres do not) and
//      whose correlation time is configured: the ROV itself moves with the pose estimator's
//      motion between pings, and the estimator's sigma is the process noise;
//   2. weigh: the ping, read once by the echo detector, is compared with each particle's own
//      map, with the beam placed at that particle's pose (ping_likelihood.hpp), before the ping
//      is added to it; the log-likelihood, tempered, is added to the particle's log-weight;
//   3. resample (systematic) when the effective number of particles falls below the threshold;
//   4. update every particle's map with the ping at the particle's pose, through the map's own
//      sensor model (the MapIntegrator the caller gives: the filter never sees the model), a
//      configured number of pings later, so that a ping is weighed against the earlier scans
//      and not against its own scan's neighbours;
//   5. estimate: the weighted mean offset and its spread; the corrected ray is the raw one at
//      that mean.
//
// A ping is placed at its own pose, so a scan taken while the ROV moves (a hovering ROV is never
// still) is motion-compensated by construction.
//
// With `method: scan_match` (localiser_scan.cpp) the same interface runs scan-to-map matching
// instead: one particle, whose offset is corrected once per completed scan (scan_match.hpp) and
// whose map holds each scan at its matched pose. With `method: kalman` (localiser_kalman.cpp) a
// Kalman filter of the horizontal position, one particle too, corrects the offset ping by ping.
//
// No clock, no threads, no I/O; deterministic for a seed (filter_random.hpp): the same rays and
// states in the same order give the same corrections and maps.

#include <cstddef>
#include <cstdint>
#include <deque>
#include <functional>
#include <optional>
#include <vector>

#include "cavemap/mapping/localise/filter_random.hpp"
#include "cavemap/mapping/localise/localise_config.hpp"
#include "cavemap/mapping/localise/ping_likelihood.hpp"
#include "cavemap/mapping/localise/pose_offset.hpp"
#include "cavemap/mapping/localise/scan_match.hpp"
#include "cavemap/mapping/localise/scan_segmenter.hpp"
#include "cavemap/mapping/octree_map.hpp"
#include "cavemap/mapping/placed_ray.hpp"
#include "cavemap/mapping/pose/rov_state.hpp"

namespace cavemap::mapping::localise {

// Updates a map with one placed ray: the map's configured sensor model. Returns the number of
// cell updates. Called once per particle per ping, so a model that learns from the pings it reads
// must learn once per ping, not once per call.
using MapIntegrator = std::function<std::uint64_t(const PlacedRay&, OctreeMap&)>;

struct Particle {
  OctreeMap map;
  PoseOffset offset;
  // The offsets (motion included) of the pings weighed but not yet in `map`, oldest first: a
  // ping joins the maps `map_delay_pings` pings later (localise_config.hpp).
  std::deque<PoseOffset> pending;
  double log_weight = 0.0;  // since the last resampling
  double score = 0.0;       // the lineage's summed log-likelihood: which particle is "best"
};

// What the filter says about one ping.
struct LocaliserEstimate {
  std::int64_t t_ns = 0;    // the state's steady-clock time
  std::int64_t utc_ns = 0;  // the ping's UTC receive time
  pose::RovState raw;
  pose::RovState corrected;  // raw shifted and turned by `offset`
  PoseOffset offset;         // the particles' weighted mean
  // The particles' weighted standard deviation: horizontal (root of the x and y variances),
  // vertical and heading.
  double spread_horizontal_m = 0.0;
  double spread_vertical_m = 0.0;
  double spread_heading_deg = 0.0;
  double effective_particles = 0.0;
  std::size_t particles = 0;
  bool weighed = false;    // this ping changed the weights
  bool resampled = false;  // ... and the particles were resampled after it
  bool predicted_only = false;
  // The scan matcher: this ping completed a scan, and what its match said.
  bool scan_completed = false;
  std::optional<ScanMatchResult> scan_match;
};

struct LocaliserStats {
  std::uint64_t pings = 0;
  std::uint64_t weighed = 0;         // pings that weighed the particles
  std::uint64_t not_usable = 0;      // the detector had nothing to say (learning, near field)
  std::uint64_t not_matched = 0;     // a scan `match` leaves out
  std::uint64_t outside_gate = 0;    // the Kalman filter: a return too far from the map's surface
  std::uint64_t predicted_only = 0;  // placed with the prediction alone
  std::uint64_t resamplings = 0;
  std::uint64_t cell_updates = 0;  // into the particles' maps
  // The scan matcher (method scan_match): completed scans, and how each ended.
  std::uint64_t scans = 0;
  std::uint64_t scans_matched = 0;        // at least one direction corrected
  std::uint64_t scans_one_direction = 0;  // ... only one horizontal direction (a tunnel)
  std::uint64_t scans_unmatched = 0;      // too few returns, no overlap, unconstrained
  std::uint64_t scans_broken = 0;         // a gap, a change of plane, too long: not matched
};

class Localiser {
 public:
  // Throws std::invalid_argument if the likelihood's parameters are unusable.
  Localiser(LocaliseConfig config, MapIntegrator integrate, MapParams map_params);

  // Every particle starts with this map (a map continued from its save); call before the first
  // ping. Their offsets start spread over the prior at the first ping: with a map to localise
  // against, the first ping's raw pose is no better than its sigma. Without (an empty map) they
  // start at zero: the first scans define the map's frame.
  void start_from(const MapSnapshot& map);

  // One ping, placed by the pose estimator with `raw_state`. Returns the estimate; `corrected`
  // (if given) receives the ray at the estimate's offset.
  LocaliserEstimate on_ray(const PlacedRay& raw_ray, const pose::RovState& raw_state,
                           PlacedRay* corrected = nullptr);
  // The prediction alone (no weighing, no map updates): for a filter that cannot keep up.
  LocaliserEstimate predict_only(const PlacedRay& raw_ray, const pose::RovState& raw_state,
                                 PlacedRay* corrected = nullptr);

  // Adds the pings still waiting for their delay (map_delay_pings) to every particle's map: at
  // the end of a run, before a particle's map is read as the finished map.
  void flush();

  // Fewer (or more) particles from now on, drawn from the current ones by their weights. 0
  // switches the filter off: from then on the correction is the last estimate, relaxing to
  // zero as its prior does (what the filter would predict without measurements).
  void set_particle_count(std::size_t n);
  [[nodiscard]] std::size_t particle_count() const { return particles_.size(); }
  [[nodiscard]] const std::vector<Particle>& particles() const { return particles_; }
  // The particle whose lineage explains the pings best so far, and its map; null with none (a
  // filter switched off by set_particle_count(0)).
  [[nodiscard]] const Particle* best() const;
  [[nodiscard]] const LocaliseConfig& config() const { return config_; }
  [[nodiscard]] const LocaliserStats& stats() const { return stats_; }
  [[nodiscard]] const PingLikelihood& likelihood() const { return likelihood_; }

 private:
  using Sigmas = PriorSigmas;
  [[nodiscard]] Sigmas prior_sigmas(const pose::RovState& s) const {
    return localise::prior_sigmas(config_, s);
  }
  // The offset a particle's pose gets: its own, plus the smoothed motion's.
  [[nodiscard]] PoseOffset applied(const PoseOffset& particle) const;
  [[nodiscard]] PoseOffset mean_offset() const;
  void smooth_motion(const pose::RovState& s, double dt_s);
  void initialise(const pose::RovState& s);
  void predict(const pose::RovState& s);
  [[nodiscard]] bool matches(const PlacedRay& ray) const;
  // Adds the tempered log-likelihoods; returns false when no particle could be told apart.
  bool weigh(const PingMeasurement& m, const PlacedRay& raw_ray, const pose::RovState& s);
  [[nodiscard]] double effective_particles() const;
  void resample(std::size_t count);
  void integrate(const PlacedRay& raw_ray, const pose::RovState& s);
  // Adds the oldest pending ping to every particle's map.
  void integrate_oldest();
  LocaliserEstimate estimate(const PlacedRay& raw_ray, const pose::RovState& s,
                             PlacedRay* corrected) const;

  // The estimate of the one-map methods (scan matcher, Kalman filter): the one particle's offset
  // and the given spreads.
  LocaliserEstimate one_map_estimate(const PlacedRay& raw_ray, const pose::RovState& s,
                                     PlacedRay* corrected, double horizontal_variance,
                                     double spread_heading_deg) const;
  // The scan matcher (method scan_match, localiser_scan.cpp): one particle, whose offset is
  // the smoothed correction and whose map holds each scan at its matched pose.
  [[nodiscard]] bool scan_mode() const { return config_.method == LocaliseMethod::scan_match; }
  LocaliserEstimate scan_on_ray(const PlacedRay& raw_ray, const pose::RovState& s,
                                PlacedRay* corrected);
  void scan_predict(const pose::RovState& s);
  // Matches the buffered scan (when `match`), then adds its pings to the map.
  std::optional<ScanMatchResult> scan_close(bool match);
  LocaliserEstimate scan_estimate(const PlacedRay& raw_ray, const pose::RovState& s,
                                  PlacedRay* corrected) const;
  // The Kalman filter (method kalman, localiser_kalman.cpp): one particle, whose offset is the
  // filter's mean and whose map holds every ping at the offset it corrected.
  [[nodiscard]] bool kalman_mode() const { return config_.method == LocaliseMethod::kalman; }
  LocaliserEstimate kalman_on_ray(const PlacedRay& raw_ray, const pose::RovState& s,
                                  PlacedRay* corrected);
  void kalman_predict(const pose::RovState& s);
  // Corrects the offset with the ping's return; false when the ping says nothing the map can
  // check (no return, no surface near it, a wall too oblique, a return outside the gate).
  bool kalman_update(const PingMeasurement& m, const PlacedRay& raw_ray, const pose::RovState& s);
  LocaliserEstimate kalman_estimate(const PlacedRay& raw_ray, const pose::RovState& s,
                                    PlacedRay* corrected) const;
  // The horizontal offset's covariance (m²).
  double kalman_pxx_ = 0.0, kalman_pxy_ = 0.0, kalman_pyy_ = 0.0;

  struct ScanPing {
    PlacedRay ray;  // with its reading
    pose::RovState state;
    std::optional<double> return_m;  // the first confirmed return, when the ping was usable
  };
  std::vector<ScanPing> scan_;     // the scan being collected
  std::vector<Vec3> scan_motion_;  // scratch: each ping's shift onto the scan's fitted motion
  std::vector<pose::RovState> scan_states_;  // scratch: the scan's states
  PoseOffset scan_target_;                   // the correction the matches found
  // Its covariance (horizontal, m²; heading, deg²).
  double scan_cov_xx_ = 0.0, scan_cov_xy_ = 0.0, scan_cov_yy_ = 0.0, scan_var_heading_ = 0.0;

  LocaliseConfig config_;
  MapIntegrator integrate_;
  PingLikelihood likelihood_;
  FilterRandom random_;
  double resolution_m_;  // the maps' cell size
  ScanSegmenter segmenter_;
  std::vector<Particle> particles_;
  std::vector<double> weights_;  // scratch: normalised weights
  std::vector<double> log_likelihoods_;
  PlacedRay scratch_;  // a particle's ray, bins copied once per ping
  // The pings weighed but not yet in the particles' maps (with their readings), oldest first.
  struct PendingPing {
    PlacedRay ray;
    pose::RovState state;
  };
  std::deque<PendingPing> pending_;
  PoseOffset fallback_;  // the correction while there are no particles
  // The smoothed raw track (motion_smoothing_s) and its shift from the raw position now.
  Vec3 smooth1_, smooth2_, motion_shift_;
  bool smoothing_ = false;
  bool started_ = false;
  bool map_empty_ = true;
  std::int64_t last_t_ns_ = 0;
  std::uint32_t weighed_since_resampling_ = 0;
  LocaliserStats stats_;
};

}  // namespace cavemap::mapping::localise
