#pragma once
// The compass heading is magnetic (docs/protocols/videoray.md, "Ports and heading reference"). A
// configured declination is applied by the decoder; without one, the boat GPS's magnetic variation
// (RMC, via the Environment) is. A true heading the source already gave (Cockpit's HDG with its
// variation) is left as it is.

#include "cavemap/drivers/environment.hpp"
#include "cavemap/protocol/records/rov.hpp"
#include "cavemap/protocol/videoray/units.hpp"

namespace cavemap::drivers::rov {

inline void complete_true_heading(protocol::RovTelemetry& t, const Environment& environment) {
  if (!t.heading_mag_deg || t.heading_true_deg || t.declination_deg ||
      !environment.magnetic_variation_deg) {
    return;
  }
  t.declination_deg = environment.magnetic_variation_deg;
  t.heading_true_deg =
      protocol::videoray::true_from_magnetic(*t.heading_mag_deg, *t.declination_deg);
}

}  // namespace cavemap::drivers::rov
