#pragma once
// Scan-to-map matching (docs/localisation.md, "Scan matching"): the returns of one completed scan
// are fitted to the surfaces of the map built from the earlier scans, over a shift in x, y and a
// turn of the heading about the scan's centre, as a correlative scan matcher does (Olson,
// "Real-time correlative scan matching", ICRA 2009): the map's occupied cells around the scan
// become a likelihood field (each cell's log-likelihood of a return there, from its distance to
// the nearest surface: a Gaussian mixed with a floor), every pose of a window is scored by brute
// force (integer cell shifts for each heading step), the best is refined by interpolation, and
// the score surface gives the match's covariance.
//
// Depth and the compass are strong priors: z is not searched, the heading only within its sigma.
// The pose estimator's sigma is a Gaussian prior on the correction (a penalty). A match is used
// only as far as it is well-conditioned: the likelihood surface alone (without the prior) must be
// sharp along a direction for that direction to be corrected. A featureless tunnel constrains
// only across: the along-tunnel component of the correction is then zero (the prior's mean).
//
// Bounded work: the likelihood field covers the scan's points and the window, at most
// `max_field_cells` cells; a scan that needs more is not matched.

#include <cstddef>
#include <cstdint>
#include <string_view>
#include <vector>

#include "cavemap/mapping/octree_map.hpp"
#include "cavemap/mapping/vec3.hpp"
#include "cavemap/protocol/common/enum_names.hpp"

namespace cavemap::mapping::localise {

struct ScanMatchParams {
  double point_sigma_m = 0.15;   // a return's spread about the map's surface (σ)
  double outlier_weight = 0.05;  // the floor of each point's likelihood
  // Each point's log-likelihood is multiplied by this: neighbouring returns share the map's
  // errors, and a scan of 200 independent points would make the match overconfident.
  double point_weight = 0.1;
  double occupied_p = 0.6;        // a map cell at least this likely occupied is a surface
  std::uint32_t min_points = 40;  // a scan with fewer returns is not matched
  // The share of the points within 2 σ of a surface at the best pose: below it the scan is
  // mostly of places the map has not seen, and the match is not used.
  double min_overlap = 0.3;
  double min_search_m = 0.5;  // the window's half-width in x and y: 3 σ of the prior, within these
  double max_search_m = 3.0;
  double max_search_heading_deg = 6.0;  // the heading's half-width: 3 σ of the prior, within this
  double heading_step_deg = 0.25;
  // A direction is corrected only where the likelihood surface alone has at most this spread.
  double max_constrained_sigma_m = 0.2;
  double max_constrained_heading_deg = 1.0;
  // ... and only by a correction at least this many of the likelihood's sigmas along it: a
  // smaller one is within the match's own noise, and applying it would add that noise to a pose
  // already as good (the pool's, whose scans agree to a few centimetres).
  double min_correction_sigmas = 2.0;
  std::size_t max_field_cells = std::size_t{1} << 24;
  // The correction is the peak of the likelihood times the prior (a posterior, for a filter that
  // uses the match alone), or of the likelihood alone (a measurement, for a caller that combines
  // it with the prior itself: the scan graph). The prior sizes the window either way. Not a
  // configuration key.
  bool peak_with_prior = true;
  friend bool operator==(const ScanMatchParams&, const ScanMatchParams&) = default;
};

// The prior on the correction this match finds, on top of where the points are placed: zero mean
// (the points are placed at the current correction) and this covariance.
struct ScanMatchPrior {
  double cov_xx = 1.0, cov_xy = 0.0, cov_yy = 1.0;  // m²
  double sigma_heading_deg = 1.0;
};

enum class ScanMatchStatus : std::uint8_t {
  matched,         // at least one direction corrected
  too_few_points,  // fewer returns than min_points
  field_too_large,
  no_overlap,     // the best pose explains fewer than min_overlap of the points
  unconstrained,  // the score is flat in every direction: nothing is corrected
  count_,
};
// In words, for the localiser's reports (not read back).
inline constexpr EnumNames<ScanMatchStatus, 5> kScanMatchStatusNames{{{
    {ScanMatchStatus::matched, "matched"},
    {ScanMatchStatus::too_few_points, "too few returns"},
    {ScanMatchStatus::field_too_large, "scan too large to match"},
    {ScanMatchStatus::no_overlap, "no overlap with the map"},
    {ScanMatchStatus::unconstrained, "unconstrained"},
}}};
static_assert(
    kScanMatchStatusNames.names_each_value_once(static_cast<std::size_t>(ScanMatchStatus::count_)));
[[nodiscard]] std::string_view to_string(ScanMatchStatus s);

struct ScanMatchResult {
  ScanMatchStatus status = ScanMatchStatus::too_few_points;
  // The correction: move the points by this shift and turn them about the pivot by this heading.
  // Zero along every direction the match does not constrain.
  double dx = 0.0, dy = 0.0, dheading_deg = 0.0;
  // The likelihood surface's own spread (the prior left out): along its sharpest and its
  // flattest horizontal direction (unit vector `flat_axis`), and in heading.
  double sigma_sharp_m = 0.0, sigma_flat_m = 0.0, sigma_heading_deg = 0.0;
  Vec3 flat_axis{1.0, 0.0, 0.0};
  // The correction's covariance after the match (the prior's along a direction not corrected).
  double cov_xx = 0.0, cov_xy = 0.0, cov_yy = 0.0;
  double post_sigma_heading_deg = 0.0;
  int constrained_axes = 0;  // horizontal directions corrected: 0, 1 (across a tunnel) or 2
  bool heading_constrained = false;
  double overlap = 0.0;
  std::size_t points = 0;
};

// Matches `points` (world frame, as placed at the current correction) to the surfaces of `map`.
// `pivot` is the ROV's reference point over the scan (the heading turns about it).
[[nodiscard]] ScanMatchResult match_scan(const std::vector<Vec3>& points, Vec3 pivot,
                                         const ScanMatchPrior& prior, const MapSnapshot& map,
                                         const ScanMatchParams& params);

// Applies a match's correction to a point placed at the previous correction.
[[nodiscard]] Vec3 apply_scan_correction(Vec3 point, Vec3 pivot, const ScanMatchResult& r);

}  // namespace cavemap::mapping::localise
