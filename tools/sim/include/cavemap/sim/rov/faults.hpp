#pragma once
// What goes wrong on a real ROV link, reproducibly (one seed): sensor noise, replies that never
// come (dropouts), replies with a corrupted byte, and garbage between replies.

#include <cstdint>
#include <random>

#include "cavemap/protocol/common/bytes.hpp"

namespace cavemap::sim::rov {

struct SensorNoise {
  double depth_sd_m = 0.0;  // Gaussian, before quantisation
  double heading_sd_deg = 0.0;
  double attitude_sd_deg = 0.0;  // pitch and roll
  double water_temp_sd_c = 0.0;
};

struct LinkFaults {
  double dropout_probability = 0.0;  // per reply: not sent at all
  double corrupt_probability = 0.0;  // per reply: one byte replaced by a random one
  double garbage_probability = 0.0;  // per reply: 1-16 random bytes sent before it
  std::uint64_t seed = 1;
};

class FaultInjector {
 public:
  FaultInjector(SensorNoise noise, LinkFaults faults)
      : noise_(noise), faults_(faults), rng_(faults.seed) {}

  [[nodiscard]] const SensorNoise& noise() const { return noise_; }
  [[nodiscard]] double gaussian(double sd);
  [[nodiscard]] bool drop();
  // Applies corruption and garbage to one reply; returns what goes on the wire.
  [[nodiscard]] protocol::ByteVector damage(protocol::ByteVector reply);

  [[nodiscard]] std::uint64_t dropped() const { return dropped_; }
  [[nodiscard]] std::uint64_t corrupted() const { return corrupted_; }
  [[nodiscard]] std::uint64_t garbage_bursts() const { return garbage_; }

 private:
  [[nodiscard]] bool chance(double p);

  SensorNoise noise_;
  LinkFaults faults_;
  std::mt19937_64 rng_;
  std::uint64_t dropped_ = 0, corrupted_ = 0, garbage_ = 0;
};

}  // namespace cavemap::sim::rov
