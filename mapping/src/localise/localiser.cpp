#include "cavemap/mapping/localise/localiser.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <utility>

namespace cavemap::mapping::localise {
namespace {

double decay(double dt_s, double tau_s) {
  return std::exp(-dt_s / tau_s);
}

// The Kalman filter looks for the surface the map expects with its own threshold and sub-rays.
PingLikelihoodParams measurement_params(const LocaliseConfig& c) {
  PingLikelihoodParams p = c.likelihood;
  if (c.method == LocaliseMethod::kalman) {
    p.occupied_p = c.kalman.occupied_p;
    p.out_of_plane_rays = c.kalman.out_of_plane_rays;
  }
  return p;
}

}  // namespace

Localiser::Localiser(LocaliseConfig config, MapIntegrator integrate, MapParams map_params)
    : config_(std::move(config)),
      integrate_(std::move(integrate)),
      likelihood_(measurement_params(config_), map_params.scale, map_params.resolution_m),
      random_(config_.seed),
      resolution_m_(map_params.resolution_m),
      segmenter_(config_.scan_match) {
  if (config_.method == LocaliseMethod::scan_graph) {
    throw std::invalid_argument(
        "localise method scan_graph solves a whole dive at once (scan_graph.hpp), not ping by "
        "ping");
  }
  particles_.resize(scan_mode() || kalman_mode() ? 1 : std::max<std::size_t>(config_.particles, 1));
  for (Particle& p : particles_) p.map = OctreeMap(map_params);
}

void Localiser::start_from(const MapSnapshot& map) {
  pending_.clear();
  scan_.clear();
  segmenter_.reset();
  for (Particle& p : particles_) {
    p.map = OctreeMap(map);
    p.pending.clear();
  }
  map_empty_ = map.empty();
}

PoseOffset Localiser::applied(const PoseOffset& particle) const {
  return {particle.shift + motion_shift_, particle.heading_deg};
}

PoseOffset Localiser::mean_offset() const {
  if (particles_.empty()) return fallback_;
  double top = -std::numeric_limits<double>::infinity();
  for (const Particle& p : particles_) top = std::max(top, p.log_weight);
  double sum = 0.0;
  PoseOffset m;
  for (const Particle& p : particles_) {
    const double w = std::exp(p.log_weight - top);
    sum += w;
    m.shift = m.shift + p.offset.shift * w;
    m.heading_deg += w * p.offset.heading_deg;
  }
  m.shift = m.shift * (1.0 / sum);
  m.heading_deg /= sum;
  return m;
}

void Localiser::smooth_motion(const pose::RovState& s, double dt_s) {
  const Vec3 p{s.position.x, s.position.y, 0.0};
  if (!(config_.motion_smoothing_s > 0.0)) {
    motion_shift_ = {};
    return;
  }
  if (!smoothing_) {
    smooth1_ = smooth2_ = p;
    smoothing_ = true;
  } else {
    // Brown's double exponential smoothing: S1 follows the raw track, S2 follows S1, and
    // 2·S1 − S2 is the level with the lag of a steady motion taken out.
    const double a = 1.0 - std::exp(-dt_s / config_.motion_smoothing_s);
    smooth1_ = smooth1_ + (p - smooth1_) * a;
    smooth2_ = smooth2_ + (smooth1_ - smooth2_) * a;
  }
  const Vec3 level = smooth1_ * 2.0 - smooth2_;
  motion_shift_ = level - p;
}

void Localiser::initialise(const pose::RovState& s) {
  started_ = true;
  last_t_ns_ = s.t_ns;
  smooth_motion(s, 0.0);
  if (map_empty_) return;  // the offsets stay zero: the first scans make the frame
  const Sigmas sg = prior_sigmas(s);
  for (Particle& p : particles_) {
    p.offset.shift = {sg.horizontal_m * random_.normal(), sg.horizontal_m * random_.normal(),
                      sg.vertical_m * random_.normal()};
    p.offset.heading_deg = sg.heading_deg * random_.normal();
  }
}

void Localiser::predict(const pose::RovState& s) {
  const double dt = std::max<double>(0.0, static_cast<double>(s.t_ns - last_t_ns_) * 1e-9);
  last_t_ns_ = std::max(last_t_ns_, s.t_ns);
  smooth_motion(s, dt);
  const double ah = decay(dt, config_.horizontal_tau_s);
  const double av = decay(dt, config_.vertical_tau_s);
  const double aa = decay(dt, config_.heading_tau_s);
  fallback_.shift = {fallback_.shift.x * ah, fallback_.shift.y * ah, fallback_.shift.z * av};
  fallback_.heading_deg *= aa;
  if (dt <= 0.0) return;
  const Sigmas sg = prior_sigmas(s);
  // The stationary sigma is kept whatever the step: x' = a·x + sqrt(1 − a²)·σ·ε.
  const double kh = std::sqrt(1.0 - ah * ah) * sg.horizontal_m;
  const double kv = std::sqrt(1.0 - av * av) * sg.vertical_m;
  const double ka = std::sqrt(1.0 - aa * aa) * sg.heading_deg;
  for (Particle& p : particles_) {
    Vec3& d = p.offset.shift;
    d.x = ah * d.x + kh * random_.normal();
    d.y = ah * d.y + kh * random_.normal();
    d.z = av * d.z + kv * random_.normal();
    p.offset.heading_deg = aa * p.offset.heading_deg + ka * random_.normal();
  }
}

bool Localiser::matches(const PlacedRay& ray) const {
  return plane_is_matched(config_.match, ray);
}

bool Localiser::weigh(const PingMeasurement& m, const PlacedRay& raw_ray, const pose::RovState& s) {
  log_likelihoods_.resize(particles_.size());
  double lo = std::numeric_limits<double>::infinity(), hi = -lo;
  for (std::size_t i = 0; i < particles_.size(); ++i) {
    correct_geometry(raw_ray, s, applied(particles_[i].offset), scratch_);
    const double ll = likelihood_.log_likelihood(m, scratch_, particles_[i].map);
    log_likelihoods_[i] = ll;
    lo = std::min(lo, ll);
    hi = std::max(hi, ll);
  }
  if (!(hi - lo > 1e-12)) return false;  // nothing tells the particles apart
  for (std::size_t i = 0; i < particles_.size(); ++i) {
    particles_[i].log_weight += config_.likelihood_weight * log_likelihoods_[i];
    particles_[i].score += log_likelihoods_[i];
  }
  return true;
}

double Localiser::effective_particles() const {
  if (particles_.empty()) return 0.0;
  double top = -std::numeric_limits<double>::infinity();
  for (const Particle& p : particles_) top = std::max(top, p.log_weight);
  double sum = 0.0, sum2 = 0.0;
  for (const Particle& p : particles_) {
    const double w = std::exp(p.log_weight - top);
    sum += w;
    sum2 += w * w;
  }
  return sum * sum / sum2;
}

void Localiser::resample(std::size_t count) {
  if (particles_.empty() || count == 0) return;
  // Systematic resampling: one uniform, `count` evenly spaced pointers into the cumulative
  // weights. Low variance, and O(N).
  double top = -std::numeric_limits<double>::infinity();
  for (const Particle& p : particles_) top = std::max(top, p.log_weight);
  weights_.resize(particles_.size());
  double sum = 0.0;
  for (std::size_t i = 0; i < particles_.size(); ++i) {
    weights_[i] = std::exp(particles_[i].log_weight - top);
    sum += weights_[i];
  }
  std::vector<Particle> next;
  next.reserve(count);
  const double step = sum / static_cast<double>(count);
  double pointer = random_.uniform() * step;
  double cumulative = weights_[0];
  std::size_t i = 0;
  for (std::size_t k = 0; k < count; ++k) {
    while (pointer > cumulative && i + 1 < particles_.size()) cumulative += weights_[++i];
    next.push_back(particles_[i]);  // the map's copy is O(1): the lineages share every brick
    next.back().log_weight = 0.0;
    pointer += step;
  }
  particles_ = std::move(next);
  weighed_since_resampling_ = 0;
  ++stats_.resamplings;
}

void Localiser::integrate(const PlacedRay& raw_ray, const pose::RovState& s) {
  map_empty_ = false;
  if (particles_.empty()) return;
  PendingPing& ping = pending_.emplace_back(PendingPing{raw_ray, s});
  ping.ray.reading = scratch_.reading;
  for (Particle& p : particles_) p.pending.push_back(applied(p.offset));
  while (pending_.size() > config_.map_delay_pings) integrate_oldest();
}

void Localiser::integrate_oldest() {
  const PendingPing& ping = pending_.front();
  scratch_.intensities = ping.ray.intensities;
  scratch_.reading = ping.ray.reading;
  for (Particle& p : particles_) {
    correct_geometry(ping.ray, ping.state, p.pending.front(), scratch_);
    p.pending.pop_front();
    stats_.cell_updates += integrate_(scratch_, p.map);
  }
  pending_.pop_front();
}

void Localiser::flush() {
  if (scan_mode() && !scan_.empty()) {
    ++stats_.scans_broken;
    scan_close(false);
  }
  while (!pending_.empty()) integrate_oldest();
}

LocaliserEstimate Localiser::estimate(const PlacedRay& raw_ray, const pose::RovState& s,
                                      PlacedRay* corrected) const {
  LocaliserEstimate e;
  e.t_ns = s.t_ns;
  e.utc_ns = raw_ray.time_ns;
  e.raw = s;
  e.particles = particles_.size();
  if (particles_.empty()) {
    e.offset = applied(fallback_);
    const Sigmas sg = prior_sigmas(s);
    e.spread_horizontal_m = std::sqrt(2.0) * sg.horizontal_m;
    e.spread_vertical_m = sg.vertical_m;
    e.spread_heading_deg = sg.heading_deg;
  } else {
    double top = -std::numeric_limits<double>::infinity();
    for (const Particle& p : particles_) top = std::max(top, p.log_weight);
    double sum = 0.0, sum2 = 0.0;
    double mx = 0, my = 0, mz = 0, mh = 0;
    for (const Particle& p : particles_) {
      const double w = std::exp(p.log_weight - top);
      sum += w;
      sum2 += w * w;
      mx += w * p.offset.shift.x;
      my += w * p.offset.shift.y;
      mz += w * p.offset.shift.z;
      mh += w * p.offset.heading_deg;
    }
    mx /= sum;
    my /= sum;
    mz /= sum;
    mh /= sum;
    double vx = 0, vy = 0, vz = 0, vh = 0;
    for (const Particle& p : particles_) {
      const double w = std::exp(p.log_weight - top) / sum;
      vx += w * (p.offset.shift.x - mx) * (p.offset.shift.x - mx);
      vy += w * (p.offset.shift.y - my) * (p.offset.shift.y - my);
      vz += w * (p.offset.shift.z - mz) * (p.offset.shift.z - mz);
      vh += w * (p.offset.heading_deg - mh) * (p.offset.heading_deg - mh);
    }
    e.offset = applied(PoseOffset{{mx, my, mz}, mh});
    e.spread_horizontal_m = std::sqrt(vx + vy);
    e.spread_vertical_m = std::sqrt(vz);
    e.spread_heading_deg = std::sqrt(vh);
    e.effective_particles = sum * sum / sum2;
  }
  e.corrected = corrected_state(s, e.offset);
  if (corrected != nullptr) *corrected = corrected_ray(raw_ray, s, e.offset);
  return e;
}

LocaliserEstimate Localiser::one_map_estimate(const PlacedRay& raw_ray, const pose::RovState& s,
                                              PlacedRay* corrected, double horizontal_variance,
                                              double spread_heading_deg) const {
  LocaliserEstimate e;
  e.t_ns = s.t_ns;
  e.utc_ns = raw_ray.time_ns;
  e.raw = s;
  e.particles = particles_.size();
  e.offset = particles_.empty() ? fallback_ : particles_[0].offset;
  e.spread_horizontal_m = std::sqrt(std::max(0.0, horizontal_variance));
  e.spread_vertical_m = prior_sigmas(s).vertical_m;
  e.spread_heading_deg = spread_heading_deg;
  e.effective_particles = static_cast<double>(particles_.size());
  e.corrected = corrected_state(s, e.offset);
  if (corrected != nullptr) *corrected = corrected_ray(raw_ray, s, e.offset);
  return e;
}

LocaliserEstimate Localiser::on_ray(const PlacedRay& raw_ray, const pose::RovState& raw_state,
                                    PlacedRay* corrected) {
  if (scan_mode()) return scan_on_ray(raw_ray, raw_state, corrected);
  if (kalman_mode()) return kalman_on_ray(raw_ray, raw_state, corrected);
  ++stats_.pings;
  if (!started_) {
    initialise(raw_state);
  } else {
    predict(raw_state);
  }
  // Read every ping, matched or not: the detector learns the head's background from all.
  const PingMeasurement m = likelihood_.read(raw_ray);
  // The particles' maps (and the corrected ray) read the ping as the filter did: once.
  scratch_.reading = m.reading;
  bool weighed = false, resampled = false;
  if (!particles_.empty()) {
    if (!matches(raw_ray)) {
      ++stats_.not_matched;
    } else if (!m.usable) {
      ++stats_.not_usable;
    } else {
      weighed = weigh(m, raw_ray, raw_state);
    }
    if (weighed) {
      ++stats_.weighed;
      ++weighed_since_resampling_;
      if (weighed_since_resampling_ >= config_.resample_min_pings &&
          effective_particles() <
              config_.resample_threshold * static_cast<double>(particles_.size())) {
        resample(particles_.size());
        resampled = true;
      }
    }
  }
  LocaliserEstimate e = estimate(raw_ray, raw_state, corrected);
  if (corrected != nullptr) corrected->reading = m.reading;
  e.weighed = weighed;
  e.resampled = resampled;
  integrate(raw_ray, raw_state);
  return e;
}

LocaliserEstimate Localiser::predict_only(const PlacedRay& raw_ray, const pose::RovState& raw_state,
                                          PlacedRay* corrected) {
  ++stats_.pings;
  ++stats_.predicted_only;
  if (scan_mode() || kalman_mode()) {
    if (!started_) {
      started_ = true;
      last_t_ns_ = raw_state.t_ns;
    } else if (scan_mode()) {
      scan_predict(raw_state);
    } else {
      kalman_predict(raw_state);
    }
    LocaliserEstimate e = scan_mode() ? scan_estimate(raw_ray, raw_state, corrected)
                                      : kalman_estimate(raw_ray, raw_state, corrected);
    e.predicted_only = true;
    return e;
  }
  if (!started_) {
    initialise(raw_state);
  } else {
    predict(raw_state);
  }
  LocaliserEstimate e = estimate(raw_ray, raw_state, corrected);
  e.predicted_only = true;
  return e;
}

void Localiser::set_particle_count(std::size_t n) {
  if (n == particles_.size()) return;
  if (scan_mode() || kalman_mode()) {
    if (n != 0) return;  // one map: no particles to add or drop
    fallback_ = particles_.empty() ? fallback_ : particles_[0].offset;
    particles_.clear();
    scan_.clear();
    pending_.clear();
    return;
  }
  if (n == 0) {
    fallback_ = mean_offset();
    particles_.clear();
    pending_.clear();
    return;
  }
  if (particles_.empty()) return;  // off stays off: there is no map left to localise against
  resample(n);
}

const Particle* Localiser::best() const {
  const Particle* best = nullptr;
  for (const Particle& p : particles_) {
    if (best == nullptr || p.score > best->score) best = &p;
  }
  return best;
}

}  // namespace cavemap::mapping::localise
