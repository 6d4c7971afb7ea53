#pragma once
// The sonar echo model: what a mechanically scanned head reads along one beam in a world, as
// intensities 0..255 per bin (0..80 dB, docs/protocols/seanet.md §8), deterministic for (seed, ping
// id).
//
// One ping, in order:
//  1. The beam is a fan of sub-rays across both of its widths (in the scan plane: narrow, the
//     Micron's ~3 degrees; across it: wide, ~35 degrees; docs/method.md, "The Micron's beam and
//     data rate"), jittered per ping, weighted by a two-way Gaussian beam pattern (-3 dB at the
//     stated full widths, cut at -24 dB) and normalised, so a wall filling the beam returns its own
//     backscatter.
//  2. Each sub-ray is cast into the world. Its hit returns the material's backscatter at the
//     incidence angle (a diffuse cos^k lobe, plus a narrow specular lobe for mirror-like
//     surfaces: tile, the water surface), less the two-way loss that the head's time-varied
//     gain leaves (a net dB per metre).
//  3. The return is spread over range: the transmit pulse, widened by the footprint's own
//     range extent on an oblique surface (a sub-ray's angular cell times tan(incidence)), as a
//     compact raised-cosine kernel (no tails: bins the echo cannot reach stay silent).
//  4. Multipath: a sub-ray that meets a mirror-like surface also goes on along its mirror
//     direction; what it meets there scatters back along the same path and arrives as a ghost
//     at the summed range, i.e. behind the mirror: the pool's false "echo" walls (thesis
//     §4.1, Figure 19). Rock and rubble mirror nothing, so a cave's walls make no ghosts (its
//     rough water surface makes weak ones).
//  5. Noise, scaled by noise_level (0: none, a clean return): speckle (the echo's power times
//     an exponential variate, as fully developed speckle), a background floor that rises
//     beyond mid range as the head's gain rises with it, and heavy near-field noise decaying
//     within the first metres, log-normal from bin to bin (transducer ring-down and the
//     vehicle's own structure): the
//     shape of the thesis's Figure 20 ("extremely noisy close to the ROV, ... little noise at
//     medium ranges, ... some noise at long ranges").
//  6. dB to counts: 255 counts = 80 dB; below 0 dB is 0.

#include <array>
#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

#include "cavemap/mapping/head_geometry.hpp"
#include "cavemap/mapping/placed_ray.hpp"
#include "cavemap/sim/world/world.hpp"

namespace cavemap::sim::world {

// Where the transducer is and how it points: the map's own beam geometry
// (mapping/head_geometry.hpp), so the simulator renders each ping exactly where the pose
// estimator places it.
using mapping::Beam;
using mapping::beam_at;
using mapping::body_to_local;
using mapping::BodyPose;
using mapping::head_frame;
using mapping::HeadFrame;
[[nodiscard]] Beam beam_of(const mapping::PlacedRay& ray);

// How a material returns sound. Backscatter (linear, relative to rock seen square on) at
// incidence theta: 10^(diffuse_db/10) cos^k(theta) + 10^(specular_db/10) exp(-(theta/lobe)^2).
struct MaterialEcho {
  double diffuse_db = 0.0;
  double lambert_exponent = 1.5;
  double specular_db = -200.0;  // the mirror's glint straight back (-200: none)
  double specular_lobe_deg = 3.0;
  double mirror_reflectance = 0.0;  // fraction of power sent on along the mirror direction
};
[[nodiscard]] std::array<MaterialEcho, kMaterialCount> default_materials();

struct EchoOptions {
  // Beam. Full widths at -3 dB. Micron-like: narrow in the scan plane, wide across it
  // (docs/method.md, "The Micron's beam and data rate", "about 3 degrees horizontal x 35 degrees
  // vertical", unconfirmed by a datasheet: change them here).
  double in_plane_width_deg = 3.0;
  double out_of_plane_width_deg = 35.0;
  int in_plane_rays = 5;       // sub-rays across each width: enough that the footprint's
  int out_of_plane_rays = 25;  // range spread is smooth (2.8 degrees apart across 2 x 35)
  // Levels (dB above the 0-count level). A rock wall seen square on at 10 m reads
  // source_db - 10 * loss = 48 dB, about 153 counts (real heads top out at 159..197, §8).
  double source_db = 51.0;
  double loss_db_per_m = 0.3;  // two-way, what the head's time-varied gain leaves
  // The transmit pulse's range extent, c tau / 2: ENSTA's 150 us at 50 m gives 0.11 m
  // (docs/method.md, "Beam-model rules from sonar mapping", rule 1). Never narrower than one bin.
  double pulse_length_m = 0.11;
  // Noise. noise_level scales every noise power (and the speckle's depth, up to 1); 0 is a
  // clean, noise-free return.
  double noise_level = 1.0;
  double background_db = 2.0;          // mean floor at short and medium range (~6 counts)
  double far_noise_rise_db = 8.0;      // the floor rises by this ...
  double far_noise_start_m = 12.0;     // ... from here (Figure 20: "a more gradual increase
  double far_noise_span_m = 10.0;      // between 15 and 20 meters") over this span
  double near_field_db = 55.0;         // ring-down at the transducer (~175 counts) ...
  double near_field_decay_m = 0.3;     // ... falling 14.5 dB per metre: gone by ~4 m ...
  double near_field_spread_db = 12.0;  // ... and wild from bin to bin (log-normal, this sigma):
                                       // Figure 20's "extremely large peak near 0"
  // How the sub-rays are traced; the physics is the same either way (a test holds the two to
  // the same bins). True: the in-plane sub-rays of each out-of-plane angle (5 rays within a few
  // degrees) are stepped together while one distance evaluation keeps all of them safe, then
  // each goes on alone. False: every sub-ray is traced on its own from the transducer, the
  // reference.
  bool bundled_tracing = true;
  // Multipath.
  bool multipath = true;
  double ghost_min_weight = 1e-4;  // skip mirror paths weaker than this (sub-ray weight x R^2)
  std::array<MaterialEcho, kMaterialCount> materials = default_materials();
  std::uint64_t seed = 1;
};

struct PingSpec {
  std::size_t bins = 0;
  double bin_length_m = 0.0;  // bin i covers [i, i + 1) * bin_length_m
  std::uint64_t ping_id = 0;  // with the seed, fixes the ping's noise and jitter
};

// What one render did (benchmarks, tests).
struct EchoStats {
  int rays = 0;         // direct sub-rays cast
  int hits = 0;         // of which hit within range
  int ghost_rays = 0;   // mirror rays cast
  int ghosts = 0;       // of which returned within range
  int trace_steps = 0;  // distance evaluations of all casts (a bundle's shared ones once)
};

class EchoModel {
 public:
  explicit EchoModel(EchoOptions options = {});

  // out.size() bins are filled (spec.bins is ignored when it differs: out decides).
  void render(const World& world, const Beam& beam, const PingSpec& spec,
              std::span<std::uint8_t> out, EchoStats* stats = nullptr) const;

  // The same, as the PlacedRay the pose estimator would hand the map for this ping.
  [[nodiscard]] mapping::PlacedRay ping(const World& world, const Beam& beam, const PingSpec& spec,
                                        std::int64_t time_ns = 0) const;

  [[nodiscard]] const EchoOptions& options() const { return options_; }
  // The parts of the model, for tests and docs.
  [[nodiscard]] double backscatter(Material m, double incidence_rad) const;  // linear
  [[nodiscard]] double background_db(double range_m) const;
  [[nodiscard]] double near_field_db(double range_m) const;

 private:
  struct SubRay {
    double a, b;  // in-plane and out-of-plane angle, radians (before jitter)
  };
  EchoOptions options_;
  std::vector<SubRay> grid_;
  double step_a_ = 0.0, step_b_ = 0.0;  // the grid's spacing, radians
};

}  // namespace cavemap::sim::world
