#include "cavemap/sim/world/accuracy.hpp"

#include <algorithm>
#include <cmath>
#include <unordered_map>
#include <utility>

namespace cavemap::sim::world {
namespace {

// Buckets are a tolerance wide; 21 bits per axis, offset to be non-negative.
constexpr std::int64_t kBucketBias = std::int64_t{1} << 20;
constexpr std::int64_t kBucketMax = (std::int64_t{1} << 21) - 1;

bool bucket_of(Vec3 p, double size, std::int64_t out[3]) {
  const double c[3] = {p.x, p.y, p.z};
  for (int i = 0; i < 3; ++i) {
    const double f = std::floor(c[i] / size);
    if (!std::isfinite(f)) return false;
    const double biased = f + static_cast<double>(kBucketBias);
    if (biased < 0.0 || biased > static_cast<double>(kBucketMax)) return false;
    out[i] = static_cast<std::int64_t>(biased);
  }
  return true;
}

std::uint64_t pack(std::int64_t x, std::int64_t y, std::int64_t z) {
  return (static_cast<std::uint64_t>(x) << 42) | (static_cast<std::uint64_t>(y) << 21) |
         static_cast<std::uint64_t>(z);
}

}  // namespace

TruthSurface truth_of(const World& world, double spacing_m) {
  TruthSurface t;
  t.samples = world.sample_walls(spacing_m);
  t.distance = [&world](Vec3 p) { return world.wall_distance(p); };
  t.signed_distance = [&world](Vec3 p) { return world.wall_signed_distance(p); };
  t.spacing_m = spacing_m;
  return t;
}

tl::expected<AccuracyMeter, std::string> AccuracyMeter::create(const TruthSurface& truth,
                                                               double cell_size_m,
                                                               AccuracyOptions options) {
  if (!(cell_size_m > 0.0) || !std::isfinite(cell_size_m)) {
    return tl::unexpected("accuracy: cell size must be a positive number of metres, got " +
                          std::to_string(cell_size_m));
  }
  if (!(options.tolerance_cells > 0.0) || !std::isfinite(options.tolerance_cells)) {
    return tl::unexpected("accuracy: tolerance must be a positive number of cells, got " +
                          std::to_string(options.tolerance_cells));
  }
  if (!truth.distance) return tl::unexpected(std::string("accuracy: the truth has no distance"));
  return AccuracyMeter(truth, cell_size_m, options);
}

AccuracyMeter::AccuracyMeter(const TruthSurface& truth, double cell_size_m, AccuracyOptions options)
    : truth_(&truth), tolerance_m_(cell_size_m * options.tolerance_cells) {}

tl::expected<void, std::string> AccuracyMeter::add(Vec3 centre) {
  std::int64_t b[3];
  if (!mapping::is_finite(centre) || !bucket_of(centre, tolerance_m_, b)) {
    return tl::unexpected(std::string("accuracy: cell centre is not finite or too far out"));
  }
  entries_.push_back({pack(b[0], b[1], b[2]), centre});
  const double d = truth_->distance(centre);
  for (std::size_t i = 0; i < kPrecisionDistancesM.size(); ++i) {
    if (d <= kPrecisionDistancesM[i]) ++within_[i];
  }
  if (d <= tolerance_m_) {
    ++precise_;
  } else if (centre.z > truth_->water_surface_z + tolerance_m_) {
    ++false_positives_.above_water;
  } else if (truth_->signed_distance && truth_->signed_distance(centre) < 0.0) {
    ++false_positives_.behind_wall;
  } else {
    ++false_positives_.open_water;
  }
  return {};
}

AccuracyReport AccuracyMeter::report() const {
  AccuracyReport r;
  r.tolerance_m = tolerance_m_;
  r.occupied_cells = entries_.size();
  r.precise_cells = precise_;
  r.precision =
      entries_.empty() ? 0.0 : static_cast<double>(precise_) / static_cast<double>(entries_.size());
  for (std::size_t i = 0; i < kPrecisionDistancesM.size(); ++i) {
    r.precision_at[i] =
        entries_.empty() ? 0.0
                         : static_cast<double>(within_[i]) / static_cast<double>(entries_.size());
  }
  r.false_positives = false_positives_;
  double covered_in_plane = 0.0, covered_fan = 0.0;
  r.surface_samples = truth_->samples.size();

  // The spatial hash: bucket -> the run of its centres in a bucket-sorted copy.
  std::vector<Entry> sorted = entries_;
  std::sort(sorted.begin(), sorted.end(),
            [](const Entry& a, const Entry& b) { return a.bucket < b.bucket; });
  std::unordered_map<std::uint64_t, std::pair<std::uint32_t, std::uint32_t>> runs;
  runs.reserve(sorted.size());
  for (std::size_t i = 0; i < sorted.size();) {
    std::size_t j = i;
    while (j < sorted.size() && sorted[j].bucket == sorted[i].bucket) ++j;
    runs.emplace(sorted[i].bucket,
                 std::pair{static_cast<std::uint32_t>(i), static_cast<std::uint32_t>(j)});
    i = j;
  }

  const double tol2 = tolerance_m_ * tolerance_m_;
  const bool with_flags = visibility_ != nullptr && visibility_->size() == truth_->samples.size();
  for (std::size_t si = 0; si < truth_->samples.size(); ++si) {
    const SurfaceSample& s = truth_->samples[si];
    const std::uint8_t flags = with_flags ? (*visibility_)[si] : 0;
    r.wall_area_m2 += s.area_m2;
    if ((flags & kVisibleInPlane) != 0) r.in_plane_area_m2 += s.area_m2;
    if ((flags & kVisibleInFan) != 0) r.fan_area_m2 += s.area_m2;
    std::int64_t b[3];
    if (!bucket_of(s.point, tolerance_m_, b)) continue;
    bool covered = false;
    // A centre within the tolerance lies in this bucket or one of its 26 neighbours.
    for (int dz = -1; dz <= 1 && !covered; ++dz)
      for (int dy = -1; dy <= 1 && !covered; ++dy)
        for (int dx = -1; dx <= 1 && !covered; ++dx) {
          const std::int64_t x = b[0] + dx, y = b[1] + dy, z = b[2] + dz;
          if (std::min({x, y, z}) < 0 || std::max({x, y, z}) > kBucketMax) continue;
          const auto it = runs.find(pack(x, y, z));
          if (it == runs.end()) continue;
          for (std::uint32_t k = it->second.first; k < it->second.second; ++k) {
            const Vec3 d = sorted[k].centre - s.point;
            if (mapping::dot(d, d) <= tol2) {
              covered = true;
              break;
            }
          }
        }
    if (covered) {
      ++r.covered_samples;
      r.covered_area_m2 += s.area_m2;
      if ((flags & kVisibleInPlane) != 0) covered_in_plane += s.area_m2;
      if ((flags & kVisibleInFan) != 0) covered_fan += s.area_m2;
    }
  }
  r.coverage = r.wall_area_m2 > 0.0 ? r.covered_area_m2 / r.wall_area_m2 : 0.0;
  r.coverage_in_plane = r.in_plane_area_m2 > 0.0 ? covered_in_plane / r.in_plane_area_m2 : 0.0;
  r.coverage_fan = r.fan_area_m2 > 0.0 ? covered_fan / r.fan_area_m2 : 0.0;
  return r;
}

tl::expected<AccuracyReport, std::string> measure_accuracy(const TruthSurface& truth,
                                                           std::span<const Vec3> centres,
                                                           double cell_size_m,
                                                           AccuracyOptions options) {
  auto meter = AccuracyMeter::create(truth, cell_size_m, options);
  if (!meter) return tl::unexpected(meter.error());
  for (std::size_t i = 0; i < centres.size(); ++i) {
    if (auto ok = meter->add(centres[i]); !ok) {
      return tl::unexpected(ok.error() + " (cell " + std::to_string(i) + ")");
    }
  }
  return meter->report();
}

}  // namespace cavemap::sim::world
