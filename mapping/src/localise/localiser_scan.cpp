// The Localiser's scan-matching method (localise.method "scan_match", docs/localisation.md,
// "Scan matching"): the pings of a scan are collected until the head has turned a full scan in
// the ROV's frame; the scan's returns, each placed at its own ping's pose (so the ROV's motion
// during the scan is compensated), are matched against the map of the earlier scans
// (scan_match.hpp); the correction the match finds is reached smoothly by the following pings;
// the scan's pings join the map at the matched pose. One particle carries the correction and
// that map, so the filter's interface (the estimate, the best particle's map) is unchanged.

#include <algorithm>
#include <cmath>

#include "cavemap/mapping/localise/localiser.hpp"

namespace cavemap::mapping::localise {
void Localiser::scan_predict(const pose::RovState& s) {
  const double dt = std::max<double>(0.0, static_cast<double>(s.t_ns - last_t_ns_) * 1e-9);
  last_t_ns_ = std::max(last_t_ns_, s.t_ns);
  if (dt <= 0.0) return;
  // The correction is the estimator's error, a first-order Gauss–Markov process: its expected
  // value decays, its variance relaxes to the estimator's own.
  const double ah = std::exp(-dt / config_.horizontal_tau_s);
  const double av = std::exp(-dt / config_.vertical_tau_s);
  const double aa = std::exp(-dt / config_.heading_tau_s);
  const Sigmas sg = prior_sigmas(s);
  scan_target_.shift = {scan_target_.shift.x * ah, scan_target_.shift.y * ah,
                        scan_target_.shift.z * av};
  scan_target_.heading_deg *= aa;
  const double grow_h = (1.0 - ah * ah) * sg.horizontal_m * sg.horizontal_m;
  scan_cov_xx_ = ah * ah * scan_cov_xx_ + grow_h;
  scan_cov_xy_ = ah * ah * scan_cov_xy_;
  scan_cov_yy_ = ah * ah * scan_cov_yy_ + grow_h;
  scan_var_heading_ =
      aa * aa * scan_var_heading_ + (1.0 - aa * aa) * sg.heading_deg * sg.heading_deg;
  fallback_.shift = {fallback_.shift.x * ah, fallback_.shift.y * ah, fallback_.shift.z * av};
  fallback_.heading_deg *= aa;
  if (particles_.empty()) return;
  PoseOffset& applied = particles_[0].offset;
  const double tau = config_.scan_match.correction_smoothing_s;
  const double k = tau > 0.0 ? 1.0 - std::exp(-dt / tau) : 1.0;
  applied.shift = applied.shift + (scan_target_.shift - applied.shift) * k;
  applied.heading_deg += (scan_target_.heading_deg - applied.heading_deg) * k;
}

std::optional<ScanMatchResult> Localiser::scan_close(bool match) {
  std::optional<ScanMatchResult> result;
  // The scan ends here however it ended: the next ping begins a new one.
  segmenter_.reset();
  if (particles_.empty() || scan_.empty()) {
    scan_.clear();
    return result;
  }
  Particle& p = particles_[0];
  // Each ping's offset from the estimator's position to where the scan places it: a straight
  // line fitted to the scan's positions (least squares in time), or nothing.
  scan_motion_.assign(scan_.size(), Vec3{});
  if (config_.scan_match.fit_scan_motion) {
    scan_states_.clear();
    for (const ScanPing& ping : scan_) scan_states_.push_back(ping.state);
    scan_motion_ = scan_motion_offsets(scan_states_);
  }
  const auto placed = [&](std::size_t i) {
    return PoseOffset{scan_target_.shift + scan_motion_[i], scan_target_.heading_deg};
  };
  if (match) {
    std::vector<Vec3> points;
    points.reserve(scan_.size());
    Vec3 centre;
    const double offset_m = likelihood_.params().return_offset_m;
    for (std::size_t i = 0; i < scan_.size(); ++i) {
      const ScanPing& ping = scan_[i];
      centre = centre + ping.state.position + scan_motion_[i];
      if (!ping.return_m) continue;
      correct_geometry(ping.ray, ping.state, placed(i), scratch_);
      points.push_back(scratch_.origin +
                       normalized(scratch_.direction) * std::max(0.0, *ping.return_m + offset_m));
    }
    const Vec3 pivot = centre * (1.0 / static_cast<double>(scan_.size())) + scan_target_.shift;
    const ScanMatchPrior prior{scan_cov_xx_, scan_cov_xy_, scan_cov_yy_,
                               std::sqrt(scan_var_heading_)};
    result = match_scan(points, pivot, prior, p.map.snapshot(), config_.scan_match.match);
    if (result->status == ScanMatchStatus::matched) {
      ++stats_.scans_matched;
      if (result->constrained_axes == 1) ++stats_.scans_one_direction;
      ++stats_.weighed;
      scan_target_.shift = scan_target_.shift + Vec3{result->dx, result->dy, 0.0};
      scan_target_.heading_deg += result->dheading_deg;
      scan_cov_xx_ = result->cov_xx;
      scan_cov_xy_ = result->cov_xy;
      scan_cov_yy_ = result->cov_yy;
      scan_var_heading_ = result->post_sigma_heading_deg * result->post_sigma_heading_deg;
    } else {
      ++stats_.scans_unmatched;
    }
  }
  // The scan joins the map at the correction it was matched to (the served map's rays, placed
  // as they came, lag behind by the smoothing).
  for (std::size_t i = 0; i < scan_.size(); ++i) {
    const ScanPing& ping = scan_[i];
    scratch_.intensities = ping.ray.intensities;
    scratch_.reading = ping.ray.reading;
    correct_geometry(ping.ray, ping.state, placed(i), scratch_);
    stats_.cell_updates += integrate_(scratch_, p.map);
  }
  map_empty_ = false;
  scan_.clear();
  return result;
}

LocaliserEstimate Localiser::scan_estimate(const PlacedRay& raw_ray, const pose::RovState& s,
                                           PlacedRay* corrected) const {
  return one_map_estimate(raw_ray, s, corrected, scan_cov_xx_ + scan_cov_yy_,
                          std::sqrt(std::max(0.0, scan_var_heading_)));
}

LocaliserEstimate Localiser::scan_on_ray(const PlacedRay& raw_ray, const pose::RovState& s,
                                         PlacedRay* corrected) {
  ++stats_.pings;
  if (!started_) {
    started_ = true;
    last_t_ns_ = s.t_ns;
    if (!map_empty_) {
      // A map to continue: the first ping's raw pose is no better than its sigma.
      const Sigmas sg = prior_sigmas(s);
      scan_cov_xx_ = scan_cov_yy_ = sg.horizontal_m * sg.horizontal_m;
      scan_var_heading_ = sg.heading_deg * sg.heading_deg;
    }
  } else {
    scan_predict(s);
  }
  const PingMeasurement m = likelihood_.read(raw_ray);
  LocaliserEstimate e = scan_estimate(raw_ray, s, corrected);
  if (corrected != nullptr) corrected->reading = m.reading;
  if (particles_.empty()) return e;
  if (!m.usable) ++stats_.not_usable;

  const ScanSegmenter::Step step = segmenter_.add(raw_ray, s);
  if (step.broke) {
    ++stats_.scans_broken;
    scan_close(false);
  }
  ScanPing& ping = scan_.emplace_back(ScanPing{raw_ray, s, std::nullopt});
  ping.ray.reading = m.reading;
  if (m.usable && m.return_m) ping.return_m = m.return_m;
  if (step.completed) {
    ++stats_.scans;
    e.scan_completed = true;
    const bool match = matches(raw_ray);
    if (!match) ++stats_.not_matched;
    e.scan_match = scan_close(match);
    e.weighed = e.scan_match && e.scan_match->status == ScanMatchStatus::matched;
  }
  return e;
}

}  // namespace cavemap::mapping::localise
