#pragma once
// The --crs and --epsg options the georeferenced commands share, and the frame they choose.

#include <optional>
#include <string>

#include <CLI/CLI.hpp>

#include "cavemap/mapping/geo/projected_frame.hpp"

namespace cavemap::tools::geo {

struct CrsOptions {
  std::string crs;          // "local", "utm" or "wgs84"; empty: the command's default
  std::optional<int> epsg;  // a UTM/UPS zone by its EPSG code (implies utm)
};
// --crs (with the choices given) and --epsg.
void add_crs_options(CLI::App& cmd, CrsOptions& o, const std::string& choices,
                     const std::string& default_crs);
// The CRS chosen: --epsg means utm.
[[nodiscard]] std::string chosen_crs(const CrsOptions& o, const std::string& default_crs);
// The projected frame at `anchor` for the options; throws CommandError.
[[nodiscard]] mapping::geo::ProjectedFrame projected_frame(
    const CrsOptions& o, const std::optional<mapping::GeoAnchor>& anchor);

// A local point as a vector file's coordinate: GeoJSON in WGS84 (RFC 7946) longitude, latitude
// and ellipsoidal height; KML longitude, latitude and height above mean sea level (what its
// "absolute" altitude means); a projected file easting, northing and height above mean sea
// level. nullopt when the point cannot be projected.
enum class VectorCoordinates { geojson_wgs84, kml_wgs84, projected };
[[nodiscard]] std::optional<mapping::Vec3> vector_point(const mapping::geo::ProjectedFrame& frame,
                                                        mapping::Vec3 local,
                                                        VectorCoordinates coordinates);

}  // namespace cavemap::tools::geo
