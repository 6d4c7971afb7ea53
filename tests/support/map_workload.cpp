#include "map_workload.hpp"

#include <cmath>
#include <numbers>
#include <random>

namespace cavemap::test {
namespace {

using mapping::Vec3;

// How far the head's own ring-down reaches: inside the beam model's default near-field cut
// (0.75 m), as it must be, or the first-strong-return rule would stop at the noise.
constexpr double kRingDownM = 0.6;

// The tunnel runs north (+y); its centre line and half-widths vary along it.
Vec3 centre(double y) {
  return {3.0 * std::sin(y / 15.0), y, -8.0 + 1.5 * std::sin(y / 9.0)};
}
double half_width(double y) {
  return 6.0 + 1.5 * std::sin(y / 7.0);
}
double half_height(double y) {
  return 4.0 + std::sin(y / 5.0 + 1.0);
}

}  // namespace

bool in_water(Vec3 p) {
  const Vec3 c = centre(p.y);
  const double dx = (p.x - c.x) / half_width(p.y);
  const double dz = (p.z - c.z) / half_height(p.y);
  const double angle = std::atan2(dz, dx);
  // Rough walls: the radius wobbles with the angle and along the tunnel.
  const double rough = 1.0 + 0.06 * std::sin(7.0 * angle + p.y) + 0.04 * std::sin(13.0 * angle);
  return dx * dx + dz * dz < rough * rough;
}

double distance_to_wall(Vec3 p, Vec3 d, double max_range) {
  constexpr double kStep = 0.02;  // m; finer than the cells the survey is mapped at
  for (double r = 0.0; r < max_range; r += kStep) {
    if (!in_water(p + d * r)) return r;
  }
  return max_range;
}

std::vector<Sweep> make_survey(const SurveyOptions& o) {
  std::mt19937 rng(o.seed);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  std::vector<Sweep> sweeps;
  const int step = protocol::seanet::kBearingUnitsPerTurn / o.pings_per_sweep;
  for (int s = 0; s < o.stations; ++s) {
    const double y = 5.0 + s * o.station_spacing_m;
    Vec3 at = centre(y);
    at.z -= 1.0;  // a little below the middle of the tunnel
    // The pilot faces along the tunnel, within a few degrees.
    const double heading = 3.0 * (unit(rng) - 0.5);
    for (int pass = 0; pass < 2; ++pass) {
      const bool vertical = pass == 0;
      if (vertical ? !o.vertical : !o.horizontal) continue;
      Sweep sw;
      sw.pose = {at, heading};
      sw.orientation = vertical ? protocol::SonarOrientation::vertical_athwartships
                                : protocol::SonarOrientation::horizontal;
      for (int p = 0; p < o.pings_per_sweep; ++p) {
        protocol::SonarPing ping;
        ping.time.utc_ns = (static_cast<std::int64_t>(sweeps.size()) * o.pings_per_sweep + p) *
                           80'000'000;  // 12.5 pings/s
        ping.time.steady_ns = ping.time.utc_ns;
        ping.bearing =
            static_cast<std::uint16_t>((p * step) % protocol::seanet::kBearingUnitsPerTurn);
        ping.bin_length_m = o.bin_length_m;
        ping.range_m = o.bin_length_m * o.bins;
        ping.mounting.orientation = sw.orientation;
        // Geometry first: where would this ping's beam meet the wall?
        ping.intensities.assign(static_cast<std::size_t>(o.bins), 0);
        auto placed = mapping::place_ping(ping, sw.pose);
        const double wall = distance_to_wall(placed->origin, placed->direction, ping.range_m + 1);
        for (int b = 0; b < o.bins; ++b) {
          const double r = (b + 0.5) * o.bin_length_m;
          double v;
          if (r < kRingDownM) {
            v = 200.0 * unit(rng);  // ring-down and reverberation near the head
          } else if (std::abs(r - wall) < 1.5 * o.bin_length_m) {
            v = 140.0 + 60.0 * unit(rng);  // the wall
          } else if (r < wall) {
            v = 25.0 * unit(rng) * unit(rng);  // water: mostly quiet
          } else {
            // Behind the wall: shadow, and now and then a multipath ghost.
            v = unit(rng) < 0.02 ? 100.0 + 80.0 * unit(rng) : 12.0 * unit(rng);
          }
          ping.intensities[static_cast<std::size_t>(b)] = static_cast<std::uint8_t>(v);
        }
        placed->intensities = ping.intensities;
        sw.rays.push_back(std::move(*placed));
        sw.pings.push_back(std::move(ping));
      }
      sweeps.push_back(std::move(sw));
    }
  }
  return sweeps;
}

}  // namespace cavemap::test
