#include "georef_options.hpp"

#include <fmt/format.h>

#include "../subcommands.hpp"

namespace cavemap::tools::geo {

void add_crs_options(CLI::App& cmd, CrsOptions& o, const std::string& choices,
                     const std::string& default_crs) {
  cmd.add_option(
      "--crs", o.crs,
      fmt::format("coordinates: {} (default {}; docs/georeferencing.md)", choices, default_crs));
  cmd.add_option("--epsg", o.epsg,
                 "a WGS 84 UTM/UPS zone by EPSG code, e.g. 32633 (default: the anchor's zone)")
      ->check(CLI::Range(1024, 32767));
}

std::string chosen_crs(const CrsOptions& o, const std::string& default_crs) {
  if (!o.crs.empty()) return o.crs;
  return o.epsg ? std::string("utm") : default_crs;
}

mapping::geo::ProjectedFrame projected_frame(const CrsOptions& o,
                                             const std::optional<mapping::GeoAnchor>& anchor) {
  if (!anchor) {
    throw CommandError(
        "the map has no geodetic anchor (no GPS fix, no pose.anchor): it cannot be georeferenced");
  }
  auto f = mapping::geo::ProjectedFrame::create(*anchor, o.epsg);
  if (!f) throw CommandError(f.error());
  return std::move(*f);
}

std::optional<mapping::Vec3> vector_point(const mapping::geo::ProjectedFrame& frame,
                                          mapping::Vec3 local, VectorCoordinates coordinates) {
  switch (coordinates) {
    case VectorCoordinates::geojson_wgs84: {
      const auto g = frame.local_frame().to_geodetic(local);
      return mapping::Vec3{g.lon_deg, g.lat_deg, g.height_m};
    }
    case VectorCoordinates::kml_wgs84: {
      const auto g = frame.to_geodetic(local);
      return mapping::Vec3{g.lon_deg, g.lat_deg, g.height_m};
    }
    case VectorCoordinates::projected:
      return frame.to_projected(local);
  }
  return std::nullopt;
}

}  // namespace cavemap::tools::geo
