#pragma once
// How well one sonar ping agrees with a map, for the localisation filter (docs/localisation.md):
// the measurement likelihood p(ping | pose, map), up to a constant shared by every pose.
//
// The ping is read once (read()): the echo detector (echo_detector.hpp) gives its near field and
// its first confirmed return, whose centre of power is where the fan model puts the wall it saw. A
// ray that carries its reading already (the daemon's ray road reads every ping once, before the map
// and the filter) is taken as read, so the filter and the fan model that builds the maps see the
// same return. Each pose hypothesis then places the beam in its own map and looks for the surface
// the map expects: the beam is marched cell by cell (the central ray, or a few sub-rays across the
// beam's widths), from the end of the near field, until the first cell the map holds as occupied.
// The nearest such surface over the sub-rays is the expected first return, r_e, and the ping's
// return r_m is compared with it as a range finder's beam model does (Thrun, Burgard and Fox,
// "Probabilistic Robotics", §6.3): a Gaussian of range_sigma_m around r_e mixed with a floor
// (outliers: speckle, a target the map has not seen, a ghost), so one bad ping cannot kill a good
// hypothesis:
//
//   ll = log(ε + (1 − ε) · exp(−(r_m − r_e)² / 2σ²))
//
// The other cases, all on the same scale:
//   - a return where the map knows no surface: if the map holds the cell at r_m as water, the
//     ping contradicts the map (ll = log ε); if it does not know the cell, the ping explains
//     nothing either way (ll as if `unexplained_sigmas` σ off);
//   - no return although the map has a surface within `no_return_range_m`: as if
//     `unexplained_sigmas` σ off (walls seen obliquely or through a weak beam edge do not always
//     answer). Beyond that range a ping without a return says nothing, as the map's sensor model
//     has it (the fan model carves only `free_without_return_m` of water for such a ping):
//     weighing it against surfaces there would score evidence the map itself does not believe;
//   - no return and no surface: ll = 0, a perfect agreement.
// Cells before the return that the map holds as occupied are exactly what makes r_e < r_m: the
// model says "the water before the return should be free" through the same term.
//
// Only the map's get(CellKey) is used, so any map type (an OctreeMap, a snapshot) will do. The
// likelihood knows nothing of the sensor model that built the map: it reads occupancy, nothing
// else, so the map's model can change without touching it.

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <numbers>
#include <optional>
#include <string>

#include "cavemap/mapping/beam_model.hpp"
#include "cavemap/mapping/cell_key.hpp"
#include "cavemap/mapping/cell_walk.hpp"
#include "cavemap/mapping/echo_detector.hpp"
#include "cavemap/mapping/log_odds.hpp"
#include "cavemap/mapping/ping_reader.hpp"
#include "cavemap/mapping/placed_ray.hpp"

namespace cavemap::mapping::localise {

struct PingLikelihoodParams {
  double range_sigma_m = 0.3;    // a return's spread about the map's surface (σ)
  double outlier_weight = 0.05;  // ε, the floor of the mixture
  double unexplained_sigmas = 1.0;
  double occupied_p = 0.6;  // a cell at least this likely occupied is a surface
  double free_p = 0.45;     // a cell at most this likely occupied is known water
  int in_plane_rays = 1;    // sub-rays across the in-plane width (1: the axis only)
  int out_of_plane_rays = 1;
  double in_plane_width_deg = 3.0;
  double out_of_plane_width_deg = 35.0;
  double min_range_m = 0.0;  // nothing nearer than this is compared (beyond the near field)
  // The echo detector's, for rays that do not carry their reading: the map's fan model's
  // (map.beam.fan.detection), set by whoever builds the filter, not a setting of its own.
  EchoDetectorParams detection;
  // The fan model's wall slope across the beam (ping_reader.hpp), measured when the ping is read
  // and handed on in its reading; set with follow_sensor_model() like `detection`.
  WallSlopeParams wall_slope;
  // How far a ping without a return is evidence of water: the map's sensor model's, set with
  // follow_sensor_model() like `detection` (infinity: the whole ping, the slice and laser models).
  double no_return_range_m = std::numeric_limits<double>::infinity();
  // Where the map puts a return's wall, from its centre of power (the fan model's
  // arc_offset_m; 0 for the slice and laser models), set with follow_sensor_model() too.
  double return_offset_m = 0.0;
  friend bool operator==(const PingLikelihoodParams&, const PingLikelihoodParams&) = default;
};

// Takes what the map's sensor model decides about a ping (its echo detector, how far a ping
// without a return is water) into the likelihood's parameters, so that the filter reads a ping
// as the maps it is weighed against were built from it.
void follow_sensor_model(PingLikelihoodParams& params, const BeamModelParams& beam);

// Empty when usable, otherwise what is wrong.
[[nodiscard]] std::string validate(const PingLikelihoodParams& params);

// One ping as the detector read it.
struct PingMeasurement {
  bool usable = false;  // false: the detector is still learning, or a wall in the near field
  double near_m = 0.0;  // the near field ends here
  double end_m = 0.0;   // the ping's last bin ends here
  std::optional<double> return_m;  // the first confirmed return's centre of power
  // The detector's reading, handed on with the ray to the maps' sensor model (none: the ray had
  // no bins to read).
  std::optional<PingReading> reading;
};

class PingLikelihood {
 public:
  // Throws std::invalid_argument if validate(params) is not empty or resolution is not positive.
  PingLikelihood(PingLikelihoodParams params, LogOddsScale scale, double resolution_m);

  [[nodiscard]] const PingLikelihoodParams& params() const { return params_; }
  // Reads a ping (its own reading if it carries one; otherwise the detector reads it and learns
  // its background from it, and the wall's slope is measured against the previous ping read):
  // once per ping, whatever the number of hypotheses it is weighed for.
  PingMeasurement read(const PlacedRay& ray);

  // The log-likelihood of the reading for the beam placed as `beam` (its origin, direction and
  // plane normal) in `map`: 0 for a perfect agreement, negative otherwise.
  template <class Map>
  [[nodiscard]] double log_likelihood(const PingMeasurement& m, const PlacedRay& beam,
                                      const Map& map) const;
  // The expected first surface along the beam, up to `limit_m`; nullopt when the map has none.
  template <class Map>
  [[nodiscard]] std::optional<double> first_surface(const PingMeasurement& m, const PlacedRay& beam,
                                                    const Map& map, double limit_m) const;

 private:
  [[nodiscard]] double score(double sigmas) const;
  // Marches from `o` along the unit `d` over [r0, r1): the range of the first cell at or above
  // the occupied value, or +infinity.
  template <class Map>
  [[nodiscard]] double march(const Map& map, Vec3 o, Vec3 d, double r0, double r1) const;

  PingLikelihoodParams params_;
  double resolution_;
  std::uint8_t occupied_value_;
  std::uint8_t free_value_;
  PingReader reader_;
  double sin_in_[8] = {}, cos_in_[8] = {};
  double sin_out_[8] = {}, cos_out_[8] = {};
};

template <class Map>
double PingLikelihood::march(const Map& map, Vec3 o, Vec3 d, double r0, double r1) const {
  constexpr double kInf = std::numeric_limits<double>::infinity();
  if (!(r1 > r0)) return kInf;
  // The map's cell walk, stopping at the first occupied cell.
  double hit = kInf;
  walk_cells(o + d * r0, d, r0, r1, resolution_, [&](CellKey key, double t_in, double) {
    if (map.get(key) < occupied_value_) return true;
    hit = t_in;
    return false;
  });
  return hit;
}

template <class Map>
std::optional<double> PingLikelihood::first_surface(const PingMeasurement& m, const PlacedRay& beam,
                                                    const Map& map, double limit_m) const {
  const Vec3 d = normalized(beam.direction);
  const Vec3 n = normalized(beam.plane_normal);
  const Vec3 u = normalized(cross(n, d));
  const double r0 = std::max(m.near_m, params_.min_range_m);
  double best = std::numeric_limits<double>::infinity();
  for (int j = 0; j < params_.out_of_plane_rays; ++j) {
    const Vec3 dj = d * cos_out_[j] + n * sin_out_[j];
    for (int i = 0; i < params_.in_plane_rays; ++i) {
      const Vec3 dir = dj * cos_in_[i] + u * sin_in_[i];
      best = std::min(best, march(map, beam.origin, dir, r0, std::min(limit_m, best)));
    }
  }
  if (!std::isfinite(best)) return std::nullopt;
  return best;
}

template <class Map>
double PingLikelihood::log_likelihood(const PingMeasurement& m, const PlacedRay& beam,
                                      const Map& map) const {
  if (!m.usable) return 0.0;
  const double sigma = params_.range_sigma_m;
  if (m.return_m) {
    const double r_m = *m.return_m;
    const auto r_e = first_surface(m, beam, map, r_m + 3.0 * sigma);
    if (r_e) return score((r_m - *r_e) / sigma);
    // No surface near the return: is the return's cell known water, or unknown?
    const Vec3 at = beam.origin + normalized(beam.direction) * r_m;
    const auto key = cell_of(at, resolution_);
    if (key && map.get(*key) <= free_value_) return score(std::numeric_limits<double>::infinity());
    return score(params_.unexplained_sigmas);
  }
  const auto r_e = first_surface(m, beam, map, std::min(m.end_m, params_.no_return_range_m));
  return r_e ? score(params_.unexplained_sigmas) : 0.0;
}

}  // namespace cavemap::mapping::localise
