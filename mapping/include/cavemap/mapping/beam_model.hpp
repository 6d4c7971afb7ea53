#pragma once
// From a placed sonar ray to cell updates: the thesis's slice model (§2.4), the laser model, an
// optional out-of-plane spread, the inverse sensor model and the multipath rule (docs/map.md).
//
// - Slice: bin i (0-based, covering [i·L, (i+1)·L) of range, L the head's real bin length, not
//   range/bins; docs/method.md corrects the thesis's λ/i) updates every cell crossed by the chord
//   across the beam's in-plane width at the bin's centre range (i + ½)·L.
// - Laser: bin i updates the one cell at (i + ½)·L on the beam axis (thesis Figure 8).
// - Out-of-plane spread (off by default): the chord is repeated across the beam's out-of-plane
//   width, at spacing of at most half a cell at that range, each copy weighted by a taper; a cell
//   met by several copies is updated once, with the largest weight.
// - Inverse sensor model: intensity 0..255 → p_s, piecewise linear through configured points,
//   then a delta in cell steps (log_odds.hpp). Each intensity's delta is computed once.
// - Near field: bins whose centre is nearer than min_range_m are ignored (pool data were noisy
//   near the head, thesis §4.1).
// - First strong return: after the first bin at or above hit_intensity, only occupied evidence
//   (or nothing) is applied, so multipath echoes and the acoustic shadow behind a wall cannot
//   carve free space through it (docs/method.md, "Beam-model rules from sonar mapping", BRUCE's
//   rule).
//
// Deterministic: the same rays in the same order give the same updates in the same order.

#include <array>
#include <cmath>
#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include <algorithm>

#include "cavemap/mapping/cell_key.hpp"
#include "cavemap/mapping/fan_model.hpp"
#include "cavemap/mapping/log_odds.hpp"
#include "cavemap/mapping/placed_ray.hpp"
#include "cavemap/mapping/segment_cells.hpp"

namespace cavemap::mapping {

// fan: the 3-D fan model (fan_model.hpp, the default); slice and laser: the thesis's (§2.4),
// integrated by BeamModel below.
enum class BeamShape : std::uint8_t { fan, slice, laser };
enum class BeamTaper : std::uint8_t { none, cosine, gaussian };
enum class AfterFirstHit : std::uint8_t { all, occupied_only, nothing };

struct InversePoint {
  double intensity;  // 0..255
  double p;          // occupancy probability, strictly between 0 and 1
  friend bool operator==(const InversePoint&, const InversePoint&) = default;
};

struct BeamModelParams {
  BeamShape shape = BeamShape::fan;
  // The Micron's beam is about 3° in the scan plane and 35° across it (docs/method.md, "The
  // Micron's beam and data rate"; check the head's datasheet).
  double in_plane_width_deg = 3.0;
  double out_of_plane_width_deg = 0.0;  // 0: no spread (the thesis's model)
  // none: equal weight; cosine: cos(π·ψ/width), 0 at the edges; gaussian: 2^−(2ψ/width)², the
  // half-power (−3 dB) beam edge at half weight.
  BeamTaper taper = BeamTaper::gaussian;
  double min_range_m =
      0.75;  // Ping360's ROS driver cut (docs/method.md, "Beam-model rules from sonar mapping")
  double max_range_m = 0.0;  // 0: every bin
  // Intensity 0..255 → p. Below the first point and above the last the end values hold.
  std::vector<InversePoint> inverse_model = {
      {0.0, 0.40}, {30.0, 0.40}, {60.0, 0.50}, {90.0, 0.75}, {255.0, 0.90}};
  double hit_intensity = 90.0;  // a "strong return"
  AfterFirstHit after_first_hit = AfterFirstHit::occupied_only;
  FanParams fan;  // the fan model's; the fields above are the slice and laser models'

  friend bool operator==(const BeamModelParams&, const BeamModelParams&) = default;
};

// An empty string when the parameters are usable, otherwise what is wrong with them.
[[nodiscard]] std::string validate(const BeamModelParams& params);

class BeamModel {
 public:
  static constexpr int kTaperLevels = 16;  // weights are quantised to sixteenths
  // A ray longer than this is a placement bug, not a sonar: refused, so a bad bin length cannot
  // stall the writer on one gigantic chord.
  static constexpr double kMaxRayRangeM = 1000.0;

  // The slice or laser model of the parameters (whatever their shape says: the fan model is
  // FanModel's, sonar_model.hpp chooses). Throws std::invalid_argument if validate(params) is not
  // empty or resolution is not positive.
  BeamModel(BeamModelParams params, LogOddsScale scale, double resolution_m);

  [[nodiscard]] const BeamModelParams& params() const { return params_; }
  [[nodiscard]] double resolution() const { return resolution_; }
  // The occupancy probability and the cell delta of one intensity.
  [[nodiscard]] double probability(std::uint8_t intensity) const { return p_[intensity]; }
  [[nodiscard]] int delta(std::uint8_t intensity) const { return delta_[kTaperLevels][intensity]; }

  // Whether a ray is usable (finite geometry, unit-length vectors, a plausible bin length).
  [[nodiscard]] bool accepts(const PlacedRay& ray) const;

  // Calls sink(CellKey, int delta) for every cell update of the ray, in order; returns how many.
  // A ray that accepts() refuses gives none.
  template <class Sink>
  std::uint64_t integrate(const PlacedRay& ray, Sink&& sink) const;

  // The geometry alone, without the out-of-plane spread: f(Vec3 a, Vec3 b, int delta) per bin
  // that contributes, with a–b the bin's chord (a == b for the laser model). integrate() is this
  // plus the cells each chord crosses; the benchmarks hand the same chords to OctoMap's own ray
  // traversal.
  template <class F>
  void for_each_chord(const PlacedRay& ray, F&& f) const;

  // Integrates straight into a map (anything with update(CellKey, int)).
  template <class Map>
  std::uint64_t integrate_into(const PlacedRay& ray, Map& map) const {
    return integrate(ray, [&map](CellKey k, int d) { map.update(k, d); });
  }

 private:
  BeamModelParams params_;
  LogOddsScale scale_;
  double resolution_;
  double half_width_cos_, half_width_sin_;
  std::array<double, 256> p_{};
  // delta_[w][i]: intensity i's delta at weight w / kTaperLevels.
  std::array<std::array<std::int8_t, 256>, kTaperLevels + 1> delta_{};
  mutable std::vector<std::pair<CellKey, std::uint8_t>> spread_cells_;  // scratch, one bin

  [[nodiscard]] int taper_level(double psi) const;
  // f(range, intensity, delta) for each bin that contributes: the near field, the range limit,
  // the first-hit rule and zero deltas applied.
  template <class F>
  void for_each_bin(const PlacedRay& ray, F&& f) const;
};

template <class F>
void BeamModel::for_each_bin(const PlacedRay& ray, F&& f) const {
  const auto& full = delta_[kTaperLevels];
  bool hit_seen = false;
  const std::size_t bins = ray.intensities.size();
  for (std::size_t i = 0; i < bins; ++i) {
    const double r = (static_cast<double>(i) + 0.5) * ray.bin_length_m;
    if (r < params_.min_range_m) continue;
    if (params_.max_range_m > 0.0 && r > params_.max_range_m) break;
    const std::uint8_t intensity = ray.intensities[i];
    const int dl = full[intensity];
    if (hit_seen) {
      if (params_.after_first_hit == AfterFirstHit::nothing) break;
      if (params_.after_first_hit == AfterFirstHit::occupied_only && dl < 0) continue;
    }
    if (static_cast<double>(intensity) >= params_.hit_intensity) hit_seen = true;
    if (dl != 0) f(r, intensity, dl);
  }
}

template <class F>
void BeamModel::for_each_chord(const PlacedRay& ray, F&& f) const {
  if (!accepts(ray)) return;
  const Vec3 o = ray.origin;
  const Vec3 d = normalized(ray.direction);
  const Vec3 u = normalized(cross(normalized(ray.plane_normal), d));  // across, in the plane
  const bool laser = params_.shape == BeamShape::laser;
  for_each_bin(ray, [&](double r, std::uint8_t, int dl) {
    if (laser) {
      const Vec3 p = o + d * r;
      f(p, p, dl);
      return;
    }
    const Vec3 along = o + d * (r * half_width_cos_);
    const Vec3 across = u * (r * half_width_sin_);
    f(along - across, along + across, dl);
  });
}

template <class Sink>
std::uint64_t BeamModel::integrate(const PlacedRay& ray, Sink&& sink) const {
  std::uint64_t updates = 0;
  if (params_.out_of_plane_width_deg <= 0.0 || params_.shape == BeamShape::laser) {
    for_each_chord(ray, [&](Vec3 a, Vec3 b, int dl) {
      updates += for_each_cell_on_segment(a, b, resolution_, [&](CellKey k) { sink(k, dl); });
    });
    return updates;
  }
  if (!accepts(ray)) return 0;
  const Vec3 o = ray.origin;
  const Vec3 d = normalized(ray.direction);
  const Vec3 n = normalized(ray.plane_normal);
  const Vec3 u = normalized(cross(n, d));
  const double spread_rad = params_.out_of_plane_width_deg * kRadPerDegree;
  for_each_bin(ray, [&](double r, std::uint8_t intensity, int) {
    const Vec3 across = u * (r * half_width_sin_);
    // Copies of the chord across the out-of-plane width, no more than half a cell apart.
    const double max_gap = 0.5 * resolution_ / r;
    const int copies = std::clamp(static_cast<int>(std::ceil(spread_rad / max_gap)) + 1, 2, 4096);
    spread_cells_.clear();
    for (int j = 0; j < copies; ++j) {
      const double psi = -0.5 * spread_rad + spread_rad * j / (copies - 1);
      const int level = taper_level(psi / spread_rad);
      if (level == 0) continue;
      const Vec3 along = o + (d * std::cos(psi) + n * std::sin(psi)) * (r * half_width_cos_);
      for_each_cell_on_segment(along - across, along + across, resolution_, [&](CellKey k) {
        spread_cells_.emplace_back(k, static_cast<std::uint8_t>(level));
      });
    }
    // One update per cell, at the largest weight that reached it; key order keeps it
    // deterministic.
    std::sort(spread_cells_.begin(), spread_cells_.end(), [](const auto& a, const auto& b) {
      return a.first < b.first || (a.first == b.first && a.second > b.second);
    });
    for (std::size_t c = 0; c < spread_cells_.size(); ++c) {
      if (c > 0 && spread_cells_[c].first == spread_cells_[c - 1].first) continue;
      const int dw = delta_[spread_cells_[c].second][intensity];
      if (dw == 0) continue;
      sink(spread_cells_[c].first, dw);
      ++updates;
    }
  });
  return updates;
}

}  // namespace cavemap::mapping
