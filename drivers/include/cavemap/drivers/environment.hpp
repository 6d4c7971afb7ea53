#pragma once
// Facts one device provides that another device's driver needs: today the GPS's magnetic
// variation, which turns the ROV compass's magnetic heading into a true heading. The App keeps
// it current from the bus; drivers read it through DriverContext::environment().

#include <cstdint>
#include <optional>

namespace cavemap::drivers {

struct Environment {
  // Magnetic variation (declination), degrees, east positive, from the boat GPS (RMC).
  std::optional<double> magnetic_variation_deg;
  std::int64_t magnetic_variation_steady_ns = 0;  // when it was last reported
};

}  // namespace cavemap::drivers
