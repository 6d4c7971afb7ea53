#include "cavemap/viewer/live_model.hpp"

#include <algorithm>
#include <cmath>

namespace cavemap::viewer {

LiveModel::LiveModel(double track_step_m, std::size_t max_track_points)
    : track_step_m_(track_step_m), max_track_points_(std::max<std::size_t>(max_track_points, 4)) {}

void LiveModel::add_pose(const PoseSample& pose) {
  pose_ = pose;
  ++poses_seen_;
  const mapping::Vec3 p = pose.state.position;
  if (!std::isfinite(p.x) || !std::isfinite(p.y) || !std::isfinite(p.z)) return;
  if (!track_.empty()) {
    const mapping::Vec3 d = p - track_.back();
    if (std::sqrt(d.x * d.x + d.y * d.y + d.z * d.z) < track_step_m_) return;
  }
  if (track_.size() >= max_track_points_) {
    // Keep every other point (the first and the newest always): the track stays bounded and
    // keeps its shape, at half the detail.
    std::vector<mapping::Vec3> thinned;
    thinned.reserve(track_.size() / 2 + 1);
    for (std::size_t i = 0; i < track_.size(); i += 2) thinned.push_back(track_[i]);
    track_ = std::move(thinned);
    ++track_generation_;
  }
  track_.push_back(p);
}

void LiveModel::add_beam(const mapping::PlacedRay& ray) {
  BeamSample b;
  b.utc_ns = ray.time_ns;
  b.origin = ray.origin;
  b.direction = ray.direction;
  b.plane_normal = ray.plane_normal;
  b.range_m = ray.bin_length_m * static_cast<double>(ray.intensities.size());
  b.sigma_m = ray.sigma_m;
  const std::size_t n = ray.intensities.size();
  const std::size_t bins = std::min(n, kProfileBins);
  b.profile.assign(bins, 0);
  for (std::size_t i = 0; i < n && bins > 0; ++i) {
    std::uint8_t& slot = b.profile[i * bins / n];
    slot = std::max(slot, ray.intensities[i]);
  }
  beams_.push_back(std::move(b));
  if (beams_.size() > kMaxBeams) beams_.pop_front();
  ++beams_seen_;
}

std::vector<const BeamSample*> LiveModel::beams_since(std::uint64_t cursor) const {
  const std::uint64_t fresh = beams_seen_ > cursor ? beams_seen_ - cursor : 0;
  const std::size_t n = static_cast<std::size_t>(std::min<std::uint64_t>(fresh, beams_.size()));
  std::vector<const BeamSample*> out;
  out.reserve(n);
  for (std::size_t i = beams_.size() - n; i < beams_.size(); ++i) out.push_back(&beams_[i]);
  return out;
}

void LiveModel::add_fix(const GpsSample& fix) {
  fix_ = fix;
  ++fixes_seen_;
}

}  // namespace cavemap::viewer
