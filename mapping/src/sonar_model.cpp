#include "cavemap/mapping/sonar_model.hpp"

#include <cmath>

namespace cavemap::mapping {

SonarModel::SonarModel(const BeamModelParams& params, LogOddsScale scale, double resolution_m)
    : shape_(params.shape) {
  if (shape_ == BeamShape::fan) {
    fan_.emplace(params.fan, scale, resolution_m);
  } else {
    slice_.emplace(params, scale, resolution_m);
  }
}

bool SonarModel::accepts(const PlacedRay& ray) const {
  if (slice_) return slice_->accepts(ray);
  if (!has_finite_geometry(ray)) return false;
  if (!(ray.bin_length_m > 0.0 && std::isfinite(ray.bin_length_m))) return false;
  if (ray.intensities.empty()) return false;
  if (ray.bin_length_m * static_cast<double>(ray.intensities.size()) > BeamModel::kMaxRayRangeM) {
    return false;
  }
  if (std::abs(norm(ray.direction) - 1.0) > 1e-3) return false;
  if (std::abs(norm(ray.plane_normal) - 1.0) > 1e-3) return false;
  return norm(cross(ray.plane_normal, ray.direction)) >= 0.5;  // more than 30° apart
}

}  // namespace cavemap::mapping
