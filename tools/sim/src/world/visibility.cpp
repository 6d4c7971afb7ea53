#include "cavemap/sim/world/visibility.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "angles.hpp"
#include "cavemap/protocol/seanet/message.hpp"
#include "cavemap/sim/world/world_sonar.hpp"

namespace cavemap::sim::world {
namespace {

constexpr std::int64_t kBias = std::int64_t{1} << 20;

}  // namespace

SurfaceVisibility::SurfaceVisibility(const World& world, const TruthSurface& truth,
                                     VisibilityOptions options)
    : world_(&world), truth_(&truth), options_(options), flags_(truth.samples.size(), 0) {
  cell_ = std::max(options_.mark_radius_m, 1e-3);
  lattice_.reserve(truth.samples.size());
  for (std::uint32_t i = 0; i < truth.samples.size(); ++i) {
    lattice_[lattice_key(truth.samples[i].point)].push_back(i);
  }
}

std::uint64_t SurfaceVisibility::lattice_key(Vec3 p) const {
  const auto c = [&](double v) {
    return static_cast<std::uint64_t>(std::clamp<std::int64_t>(
        static_cast<std::int64_t>(std::floor(v / cell_)) + kBias, 0, (kBias << 1) - 1));
  };
  return (c(p.x) << 42) | (c(p.y) << 21) | c(p.z);
}

void SurfaceVisibility::mark(Vec3 hit, std::uint8_t flag) {
  const double r2 = options_.mark_radius_m * options_.mark_radius_m;
  for (int dz = -1; dz <= 1; ++dz)
    for (int dy = -1; dy <= 1; ++dy)
      for (int dx = -1; dx <= 1; ++dx) {
        const Vec3 q{hit.x + dx * cell_, hit.y + dy * cell_, hit.z + dz * cell_};
        const auto it = lattice_.find(lattice_key(q));
        if (it == lattice_.end()) continue;
        for (const std::uint32_t i : it->second) {
          const Vec3 d = truth_->samples[i].point - hit;
          if (mapping::dot(d, d) <= r2) flags_[i] |= flag;
        }
      }
}

void SurfaceVisibility::add_ping(const Beam& beam) {
  const Vec3 d0 = mapping::normalized(beam.direction);
  Vec3 n0 = beam.plane_normal - d0 * mapping::dot(beam.plane_normal, d0);
  if (mapping::norm(n0) < 1e-9) return;
  n0 = mapping::normalized(n0);
  const Vec3 lat0 = mapping::cross(n0, d0);
  const double half_a = options_.half_bearing_step_deg * kDeg;
  const double half_b = options_.fan ? options_.fan_half_width_deg * kDeg : 0.0;
  const double cos_max = std::cos(options_.max_incidence_deg * kDeg);

  // Elevations are stepped so that neighbouring hits are hit_spacing_m apart at the range the
  // last ray hit (a shorter range next needs no more, a longer one is caught at the next step).
  double b = 0.0;
  // The in-plane row first, then outwards on both sides.
  for (int side = 0; side < (half_b > 0.0 ? 3 : 1); ++side) {
    b = 0.0;
    double range = options_.max_range_m;
    while (true) {
      if (side > 0) {
        b += options_.hit_spacing_m / std::max(range, 1.0);
        if (b > half_b) break;
      }
      const double elevation = side == 2 ? -b : b;
      const double ce = std::cos(elevation), se = std::sin(elevation);
      const std::uint8_t flag = side == 0 ? (kVisibleInPlane | kVisibleInFan) : kVisibleInFan;
      // Across the in-plane width at the same spacing, judged by the central ray's range.
      double first_range = options_.max_range_m;
      int count = 1;
      for (int k = 0; k < count; ++k) {
        const double a =
            count == 1 ? 0.0 : -half_a + 2.0 * half_a * (k + 0.5) / static_cast<double>(count);
        const Vec3 dir = (d0 * std::cos(a) + lat0 * std::sin(a)) * ce + n0 * se;
        ++casts_;
        const auto hit = world_->cast(beam.origin, dir, options_.max_range_m);
        if (k == 0 && count == 1) {
          first_range = hit ? hit->range_m : options_.max_range_m;
          // Now that the range is known, the row needs this many rays.
          const int needed =
              static_cast<int>(std::ceil(2.0 * half_a * first_range / options_.hit_spacing_m));
          if (needed > 1) {
            count = needed;
            k = -1;  // start the row over with its proper spacing
            continue;
          }
        }
        if (!hit || hit->range_m < options_.near_m || is_water_surface(hit->material)) continue;
        if (-mapping::dot(dir, hit->normal) < cos_max) continue;
        mark(hit->point, flag);
      }
      range = first_range;
      if (side == 0) break;
    }
  }
}

double SurfaceVisibility::area_m2(std::uint8_t flag) const {
  double a = 0.0;
  for (std::size_t i = 0; i < flags_.size(); ++i) {
    if ((flags_[i] & flag) != 0) a += truth_->samples[i].area_m2;
  }
  return a;
}

std::optional<std::vector<std::uint8_t>> survey_visibility(std::shared_ptr<const World> world,
                                                           std::shared_ptr<const Survey> survey,
                                                           const TruthSurface& truth,
                                                           VisibilityOptions options,
                                                           const std::atomic<bool>* cancel) {
  const double duration = survey->duration_s();
  // The echo model is not used: only the beams' geometry.
  const WorldSonarView view(world, EchoModel(EchoOptions{}), survey_head_pose(survey, 0, 1.0));
  SurfaceVisibility visible(*world, truth, options);
  int bearing = protocol::seanet::kBearingAhead;
  for (double t = 0.0; t < duration; t += 1.0 / kNominalPingsPerSecond) {
    if (cancel != nullptr && cancel->load(std::memory_order_relaxed)) return std::nullopt;
    const double angle = (bearing - protocol::seanet::kBearingAhead) *
                         (2.0 * std::numbers::pi / protocol::seanet::kBearingUnitsPerTurn);
    visible.add_ping(view.beam(angle, static_cast<std::int64_t>(t * 1e9)));
    bearing = (bearing + kNominalStepUnits) % protocol::seanet::kBearingUnitsPerTurn;
  }
  return visible.flags();
}

}  // namespace cavemap::sim::world
