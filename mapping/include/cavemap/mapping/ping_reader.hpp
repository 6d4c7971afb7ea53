#pragma once
// A ping read once, where it is placed, as the fan model uses it (docs/map.md, "The echo
// detector" and "A wall met obliquely"): the echo detector's reading, and the slope across the
// beam of the wall the first return came from, measured against the previous ping of the same
// scan. Both go into the ray's reading, which travels with the ray into the log, so a map rebuilt
// from logged rays, or a particle's map made from the same ping at another pose, reads every ping
// as the live map did.

#include <cstdint>
#include <string>

#include "cavemap/mapping/echo_detector.hpp"
#include "cavemap/mapping/placed_ray.hpp"

namespace cavemap::mapping {

struct WallSlopeParams {
  // The slope is used up to the slope of a wall at this incidence (0: never measured); a steeper
  // change in range between two pings is two surfaces, not one wall across the beam.
  double max_incidence_deg = 75.0;
  double max_gap_s = 1.0;  // the previous ping counts only if at most this much earlier
  friend bool operator==(const WallSlopeParams&, const WallSlopeParams&) = default;
};

// Empty when usable, otherwise what is wrong.
[[nodiscard]] std::string validate(const WallSlopeParams& params);

// The slope to use for a return at `range_m` (m per radian of in-plane angle): `slope` if it is
// finite and no steeper than a wall at max_incidence_deg, else 0. What the fan model applies to a
// logged slope too.
[[nodiscard]] double usable_wall_slope(double slope, double range_m, double max_incidence_deg);

class PingReader {
 public:
  // Throws std::invalid_argument if validate(detection) or validate(slope) is not empty.
  PingReader(EchoDetectorParams detection, WallSlopeParams slope);

  // Reads the ray's ping (the detector learns its background from it) and measures the wall's
  // slope against the previous ping read; remembers this one's return for the next.
  PingReading read(const PlacedRay& ray);

  [[nodiscard]] const EchoDetector& detector() const { return detector_; }

 private:
  EchoDetector detector_;
  WallSlopeParams slope_;
  // The previous ping's return: its centre of power on the beam's axis, and its scan plane.
  bool previous_valid_ = false;
  std::int64_t previous_time_ns_ = 0;
  Vec3 previous_point_;
  Vec3 previous_normal_;
};

}  // namespace cavemap::mapping
