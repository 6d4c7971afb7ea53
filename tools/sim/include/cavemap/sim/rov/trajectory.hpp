#pragma once
// What the simulated ROV really does: its state as a function of time since the simulation
// started. The simulated surveys provide these (rov_trajectory in world/survey_devices.hpp);
// tests pass their own.

#include <cstdint>
#include <functional>

namespace cavemap::sim::rov {

struct RovTruth {
  double depth_m = 0.0;      // below the surface, positive down
  double heading_deg = 0.0;  // magnetic, as the compass sees it, [0, 360)
  double pitch_deg = 0.0;
  double roll_deg = 0.0;
  double water_temp_c = 15.0;
};

using Trajectory = std::function<RovTruth(double t_s)>;

// What a simulator sent and when (CLOCK_MONOTONIC), before noise and quantisation: the truth a
// test compares the published telemetry with.
struct Emitted {
  std::int64_t steady_ns = 0;
  RovTruth truth;
};

// A dive: down at 0.25 m/s to 12 m, then holding; turning at 6°/s from north; pitch and roll
// rocking by a few degrees; water cooling slowly with depth.
[[nodiscard]] Trajectory default_dive();

// The same state at every instant.
[[nodiscard]] Trajectory constant(RovTruth state);

}  // namespace cavemap::sim::rov
