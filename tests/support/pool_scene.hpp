#pragma once
// A test fixture for the simulated SeaNet head's protocol tests: a round pool wall seen by a head
// in the pool's plane, with the near-field noise and speckle a real head shows ("heavy noise
// near the head", docs/sonar.md). Deterministic for a seed: the same ping (index and bearing)
// always returns the same bins, so a test can recompute what the head sent. The simulated
// worlds (tools/sim world/: the pool and the cave, in 3-D, through the echo model) are the one
// simulated world of `cavemap sim` and the accuracy tests; this is only the smallest scene a
// protocol test can check bin for bin.

#include <cstdint>

#include "cavemap/sim/sonar_scene.hpp"

namespace cavemap::test {

class PoolScene final : public sim::SonarScene {
 public:
  struct Options {
    double radius_m = 5.0;
    double head_x_m = 1.0;       // the head relative to the pool's centre (x = the head's forward
    double head_y_m = -0.5;      // direction, y = its right), metres
    double wall_peak = 200.0;    // intensity of the wall echo's peak
    double wall_sigma_m = 0.08;  // echo spread across range
    double near_field_peak = 160.0;    // noise right at the transducer ...
    double near_field_decay_m = 0.35;  // ... falling off with this e-folding distance
    double speckle = 14.0;             // background noise amplitude
    double shadow = 0.3;               // what is left of the background behind the wall
    std::uint64_t seed = 1;
  };

  PoolScene() : PoolScene(Options{}) {}
  explicit PoolScene(Options options) : options_(options) {}

  void render(const sim::SceneRequest& request, std::span<std::uint8_t> out) override;

  // Distance from the head to the wall along a head-frame angle (for tests).
  [[nodiscard]] double wall_distance(double angle_rad) const;
  [[nodiscard]] const Options& options() const { return options_; }

 private:
  Options options_;
};

}  // namespace cavemap::test
