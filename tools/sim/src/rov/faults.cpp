#include "cavemap/sim/rov/faults.hpp"

namespace cavemap::sim::rov {

bool FaultInjector::chance(double p) {
  if (p <= 0.0) return false;
  return std::uniform_real_distribution<double>(0.0, 1.0)(rng_) < p;
}

double FaultInjector::gaussian(double sd) {
  if (sd <= 0.0) return 0.0;
  return std::normal_distribution<double>(0.0, sd)(rng_);
}

bool FaultInjector::drop() {
  if (!chance(faults_.dropout_probability)) return false;
  ++dropped_;
  return true;
}

protocol::ByteVector FaultInjector::damage(protocol::ByteVector reply) {
  std::uniform_int_distribution<int> byte(0, 255);
  if (!reply.empty() && chance(faults_.corrupt_probability)) {
    std::uniform_int_distribution<std::size_t> where(0, reply.size() - 1);
    const std::size_t i = where(rng_);
    std::uint8_t b;
    do {
      b = static_cast<std::uint8_t>(byte(rng_));
    } while (b == reply[i]);  // a real change, or the test learns nothing
    reply[i] = b;
    ++corrupted_;
  }
  if (chance(faults_.garbage_probability)) {
    const int n = std::uniform_int_distribution<int>(1, 16)(rng_);
    protocol::ByteVector out;
    for (int i = 0; i < n; ++i) out.push_back(static_cast<std::uint8_t>(byte(rng_)));
    out.insert(out.end(), reply.begin(), reply.end());
    ++garbage_;
    return out;
  }
  return reply;
}

}  // namespace cavemap::sim::rov
