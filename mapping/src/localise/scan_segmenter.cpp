#include "cavemap/mapping/localise/scan_segmenter.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "cavemap/mapping/localise/pose_offset.hpp"

namespace cavemap::mapping::localise {
namespace {

constexpr double kRadToDeg = 180.0 / std::numbers::pi;
// A scan plane turned further than this (in the ROV's frame) is a new scan: the head remounted.
constexpr double kSamePlaneCos = 0.94;  // 20°
// A horizontal scan plane has a near-vertical normal.
constexpr double kHorizontalPlaneNormalZ = 0.7071;

}  // namespace

ScanSegmenter::Step ScanSegmenter::add(const PlacedRay& ray, const pose::RovState& state) {
  Step step;
  // The head's turn is followed in the ROV's frame, so the ROV's own turns do not count.
  const Vec3 d = turn_by_heading(normalized(ray.direction), -state.heading_deg);
  const Vec3 n = turn_by_heading(normalized(ray.plane_normal), -state.heading_deg);
  if (pings_ > 0) {
    const double gap_s = static_cast<double>(state.t_ns - last_t_ns_) * 1e-9;
    if (gap_s > config_.max_gap_s || std::abs(dot(n, last_normal_)) < kSamePlaneCos ||
        pings_ >= config_.max_scan_pings) {
      step.broke = true;
      reset();
    } else {
      turned_deg_ += std::acos(std::clamp(dot(d, last_direction_), -1.0, 1.0)) * kRadToDeg;
    }
  }
  last_direction_ = d;
  last_normal_ = n;
  last_t_ns_ = state.t_ns;
  ++pings_;
  // (a hundredth of a degree short of it is the arc-cosines' rounding, not a missing ping)
  if (turned_deg_ >= config_.scan_turn_deg - 0.01) {
    step.completed = true;
    reset();
  }
  return step;
}

void ScanSegmenter::reset() {
  pings_ = 0;
  turned_deg_ = 0.0;
}

bool plane_is_matched(MatchScans which, const PlacedRay& ray) {
  switch (which) {
    case MatchScans::all:
      return true;
    case MatchScans::none:
      return false;
    case MatchScans::horizontal:
      return std::abs(normalized(ray.plane_normal).z) >= kHorizontalPlaneNormalZ;
    case MatchScans::vertical:
      return std::abs(normalized(ray.plane_normal).z) < kHorizontalPlaneNormalZ;
  }
  return false;
}

std::vector<Vec3> scan_motion_offsets(const std::vector<pose::RovState>& scan) {
  std::vector<Vec3> out(scan.size());
  if (scan.size() < 2) return out;
  const double t0 = static_cast<double>(scan.front().t_ns) * 1e-9;
  double st = 0, stt = 0;
  Vec3 sp, stp;
  for (const pose::RovState& s : scan) {
    const double t = static_cast<double>(s.t_ns) * 1e-9 - t0;
    const Vec3 q{s.position.x, s.position.y, 0.0};
    st += t;
    stt += t * t;
    sp = sp + q;
    stp = stp + q * t;
  }
  const double n = static_cast<double>(scan.size());
  const double var = stt - st * st / n;
  const Vec3 mean = sp * (1.0 / n);
  const Vec3 slope = var > 1e-9 ? (stp - sp * (st / n)) * (1.0 / var) : Vec3{};
  for (std::size_t i = 0; i < scan.size(); ++i) {
    const double t = static_cast<double>(scan[i].t_ns) * 1e-9 - t0;
    const Vec3 fit = mean + slope * (t - st / n);
    out[i] = {fit.x - scan[i].position.x, fit.y - scan[i].position.y, 0.0};
  }
  return out;
}

}  // namespace cavemap::mapping::localise
