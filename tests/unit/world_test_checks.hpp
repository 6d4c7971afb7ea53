#pragma once
// What the simulated worlds' tests share: radians per degree, and two points compared axis by
// axis.

#include <gtest/gtest.h>

#include <numbers>

#include "cavemap/sim/world/world.hpp"

namespace cavemap::test::world {

inline constexpr double kDeg = std::numbers::pi / 180.0;

inline void expect_near(sim::world::Vec3 a, sim::world::Vec3 b, double tol = 1e-12) {
  EXPECT_NEAR(a.x, b.x, tol);
  EXPECT_NEAR(a.y, b.y, tol);
  EXPECT_NEAR(a.z, b.z, tol);
}

}  // namespace cavemap::test::world
