#pragma once
// What a simulated sonar head "sees": the echo intensities along one beam.
//
// The simulated head asks its scene once per ping, in the head's own frame: it knows only where
// its transducer points and how it samples. A world that moves the ROV (`cavemap sim`, world/)
// implements SonarScene by holding the simulated ROV's pose and the head's mounting, and turns
// (time, bearing in the head frame) into a ray in the world; the head needs no change for it.

#include <cstddef>
#include <cstdint>
#include <span>

namespace cavemap::sim {

struct SceneRequest {
  std::uint16_t bearing = 3200;  // the transducer, head frame, 1/16 gradian (3200 = forward)
  double angle_rad = 0.0;        // the same: radians from the head's forward, positive to its
                                 // right (starboard on an upright head), in [-pi, pi)
  std::size_t bins = 0;          // samples along the beam
  double bin_length_m = 0.0;     // bin i covers [i, i + 1) * bin_length_m from the transducer
  std::int64_t time_ns = 0;      // steady-clock time of the ping (for moving worlds)
  std::uint64_t ping_index = 0;  // pings since the head started (for deterministic noise)
};

class SonarScene {
 public:
  virtual ~SonarScene() = default;
  // Fills out (out.size() == request.bins) with return intensities 0..255 (0..80 dB,
  // docs/protocols/seanet.md §8).
  virtual void render(const SceneRequest& request, std::span<std::uint8_t> out) = 0;
};

}  // namespace cavemap::sim
