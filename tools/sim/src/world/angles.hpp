#pragma once
// Angle constants of the simulated worlds' sources, in one place.

#include <numbers>

namespace cavemap::sim::world {

inline constexpr double kPi = std::numbers::pi;
inline constexpr double kDeg = kPi / 180.0;  // radians per degree

}  // namespace cavemap::sim::world
