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

}  // namespace cavemap::tools::geo
