#pragma once
// What part of a world's walls a survey could have seen: the denominators of the accuracy
// measure's "in-plane-visible" and "fan-visible" coverage (docs/accuracy.md).
//
// Coverage against the whole world says as much about the survey as about the map: a few
// stations of planar scans see only lines of the walls. So the walls are also classed by what
// the sonar's geometry allowed, ray-cast from each ping's true beam:
//   - in-plane visible: hit by a ray in the scan plane (elevation 0), within half a bearing step
//     of the beam's axis (consecutive pings then tile the plane);
//   - fan visible: the same over the beam's whole out-of-plane width (±half of it);
// in both cases between the near-field cut and the maximum range, at an incidence of at most
// max_incidence_deg, on a wall (not the water surface), and not behind anything else.
//
// Rays are spaced so that their hits lie no more than `hit_spacing_m` apart at the range they
// hit, and a truth sample is marked when a hit lies within `mark_radius_m` of it (the samples
// are a lattice of spacing s: a radius of s covers every sample whose cube a ray enters). The
// cost is one cast per ray: tens of casts a ping in-plane, a few hundred over the fan.

#include <atomic>
#include <cstdint>
#include <memory>
#include <optional>
#include <unordered_map>
#include <vector>

#include "cavemap/sim/world/accuracy.hpp"
#include "cavemap/sim/world/echo_model.hpp"
#include "cavemap/sim/world/survey.hpp"
#include "cavemap/sim/world/world.hpp"

namespace cavemap::sim::world {

struct VisibilityOptions {
  double near_m = 3.0;
  double max_range_m = 30.0;
  double half_bearing_step_deg = 0.9;  // 1.8° steps, the surveys' default
  double fan_half_width_deg = 17.5;    // half the Micron's 35°
  double max_incidence_deg = 75.0;
  double hit_spacing_m = 0.1;
  double mark_radius_m = 0.1;
  bool fan = true;  // false: the in-plane set only (cheap)
};

class SurfaceVisibility {
 public:
  // The world and the truth must outlive this.
  SurfaceVisibility(const World& world, const TruthSurface& truth, VisibilityOptions options = {});

  // One ping's true beam.
  void add_ping(const Beam& beam);

  // Per truth sample (TruthSurface::samples order): kVisibleInPlane | kVisibleInFan.
  [[nodiscard]] const std::vector<std::uint8_t>& flags() const { return flags_; }
  [[nodiscard]] double area_m2(std::uint8_t flag) const;
  [[nodiscard]] std::uint64_t casts() const { return casts_; }

 private:
  void mark(Vec3 hit, std::uint8_t flag);
  std::uint64_t lattice_key(Vec3 p) const;

  const World* world_;
  const TruthSurface* truth_;
  VisibilityOptions options_;
  std::vector<std::uint8_t> flags_;
  std::unordered_map<std::uint64_t, std::vector<std::uint32_t>> lattice_;  // cell -> samples
  double cell_ = 0.1;
  std::uint64_t casts_ = 0;
};

// The head's nominal ping schedule in a survey: continuous scanning in 1.8° steps at 12.8 pings
// per survey second, as the generated cavemapd configuration sets the head up (survey_run.cpp).
inline constexpr double kNominalPingsPerSecond = 12.8;
inline constexpr int kNominalStepUnits = 32;  // 1.8° in 1/16 gradian

// What a survey could see, from that schedule at the head's true pose: for a report when the
// pings the head really sent are not at hand (`cavemap demo` measures the daemon's map). The
// simulated head's own schedule differs a little (its motor, pings it lost), so the sets are
// what the survey's geometry allows, not exactly what that run saw. Nullopt if `cancel` was set
// before it finished.
[[nodiscard]] std::optional<std::vector<std::uint8_t>> survey_visibility(
    std::shared_ptr<const World> world, std::shared_ptr<const Survey> survey,
    const TruthSurface& truth, VisibilityOptions options = {},
    const std::atomic<bool>* cancel = nullptr);

}  // namespace cavemap::sim::world
