#pragma once
// The map's local frame: east-north-up metres around a geodetic anchor, by GeographicLib's
// LocalCartesian (WGS84), so that a map can be geo-referenced again on export.
//
// The anchor is where mean sea level lies under the first good position fix (docs/pose.md):
// latitude and longitude of that fix, and as height the ellipsoidal height of mean sea level
// there, which is the geoid separation (ellipsoidal height = MSL altitude + geoid separation,
// with MSL altitude 0). So z = 0 is the sea surface at the anchor and the ROV's z is minus its
// depth, whatever the GPS says its antenna's altitude is.

#include <cstdint>
#include <memory>
#include <string>

#include "cavemap/mapping/vec3.hpp"

namespace cavemap::mapping::pose {

struct GeoAnchor {
  double lat_deg = 0.0;  // WGS84
  double lon_deg = 0.0;
  double height_m = 0.0;  // ellipsoidal height of the local frame's origin
  // False when the fix carried no geoid separation: height_m then assumes the geoid on the
  // ellipsoid (off by up to about 100 m; horizontal positions are unaffected to millimetres).
  bool geoid_known = true;
  std::string source;       // "config", or the device whose fix set it: "gps", "tether"
  std::int64_t utc_ns = 0;  // UTC receive time of that fix (0 when configured)
};

struct Geodetic {
  double lat_deg = 0.0;
  double lon_deg = 0.0;
  double height_m = 0.0;  // ellipsoidal
};

class LocalFrame {
 public:
  explicit LocalFrame(const GeoAnchor& anchor);
  ~LocalFrame();
  LocalFrame(const LocalFrame& other);
  LocalFrame& operator=(const LocalFrame& other);
  LocalFrame(LocalFrame&&) noexcept;
  LocalFrame& operator=(LocalFrame&&) noexcept;

  [[nodiscard]] const GeoAnchor& anchor() const { return anchor_; }
  // x east, y north, z up (metres from the anchor).
  [[nodiscard]] Vec3 to_local(const Geodetic& g) const;
  [[nodiscard]] Geodetic to_geodetic(Vec3 local) const;

 private:
  struct Impl;  // GeographicLib stays out of this header (it is a private dependency)
  GeoAnchor anchor_;
  std::unique_ptr<Impl> impl_;
};

}  // namespace cavemap::mapping::pose
