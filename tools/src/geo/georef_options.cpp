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

}  // namespace cavemap::tools::geo
