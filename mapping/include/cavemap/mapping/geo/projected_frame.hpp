#pragma once
// The map's local frame in a projected CRS: UTM (or UPS near the poles) on WGS84, through
// GeographicLib (docs/georeferencing.md).
//
//   local (x east, y north, z up, m, at the anchor)  --LocalCartesian-->  WGS84 (lat, lon, h)
//   WGS84  --Transverse Mercator (UTMUPS)-->  (easting, northing) in the zone
//
// Heights leave as metres above mean sea level: the ellipsoidal height less the anchor's
// (which is mean sea level there, docs/pose.md), so the geoid is taken as level across the
// site. The local frame's axes are not the grid's: they differ by the meridian convergence
// (up to about 3 degrees at the edge of a zone) and by the grid's scale (0.9996 to 1.0010),
// which is why every point is transformed, never the frame shifted.
//
// The zone is the anchor's standard zone, or the one an EPSG code names (WGS 84 / UTM zone
// 1..60 N: 32601..32660, S: 32701..32760; UPS N 32661, S 32761); a point farther than about
// 9 degrees of longitude from the zone's central meridian cannot be projected (an error).

#include <memory>
#include <optional>
#include <string>

#include <tl/expected.hpp>

#include "cavemap/mapping/map_params.hpp"
#include "cavemap/mapping/pose/local_frame.hpp"
#include "cavemap/mapping/vec3.hpp"

namespace cavemap::mapping::geo {

class ProjectedFrame {
 public:
  // `epsg` empty: the anchor's standard UTM/UPS zone. An error names a code that is not
  // WGS 84 UTM/UPS, or an anchor that cannot be projected in the zone.
  static tl::expected<ProjectedFrame, std::string> create(const GeoAnchor& anchor,
                                                          std::optional<int> epsg = {});

  [[nodiscard]] int epsg() const { return epsg_; }
  [[nodiscard]] int zone() const { return zone_; }  // 0: UPS
  [[nodiscard]] bool north() const { return north_; }
  // "WGS 84 / UTM zone 33N", "WGS 84 / UPS North (E,N)".
  [[nodiscard]] std::string name() const;
  [[nodiscard]] const pose::LocalFrame& local_frame() const { return local_; }

  // x easting, y northing (m), z height above mean sea level (m). nullopt when the point
  // falls outside what the zone can project.
  [[nodiscard]] std::optional<Vec3> to_projected(Vec3 local) const;
  [[nodiscard]] std::optional<Vec3> to_projected(const pose::Geodetic& g) const;
  // The inverse: a grid point (easting, northing, height above MSL) in the local frame.
  [[nodiscard]] std::optional<Vec3> to_local(Vec3 projected) const;
  // WGS84 longitude, latitude and height above mean sea level of a local point.
  [[nodiscard]] pose::Geodetic to_geodetic(Vec3 local) const;

  // The anchor on the grid, and the grid's convergence (degrees from true north to grid
  // north, clockwise) and scale there.
  [[nodiscard]] Vec3 anchor_projected() const { return anchor_projected_; }
  [[nodiscard]] double convergence_deg() const { return convergence_deg_; }
  [[nodiscard]] double scale() const { return scale_; }

  // What to add to the grid coordinates for small local ones (CloudCompare's Global Shift:
  // local = global + shift): minus the anchor's easting and northing, each rounded down to a
  // whole kilometre, and 0 in height. Points of a site within tens of kilometres then stay
  // below 100 km, where a float holds millimetres.
  [[nodiscard]] Vec3 global_shift() const;

 private:
  ProjectedFrame(const GeoAnchor& anchor, int zone, bool north);

  pose::LocalFrame local_;
  double msl_height_m_ = 0.0;  // the anchor's ellipsoidal height: mean sea level there
  int zone_ = 0;
  bool north_ = true;
  int epsg_ = 0;
  Vec3 anchor_projected_;
  double convergence_deg_ = 0.0;
  double scale_ = 1.0;
};

}  // namespace cavemap::mapping::geo
