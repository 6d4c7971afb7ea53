#pragma once
// `cavemap export`'s GIS formats (docs/georeferencing.md): the plan view and a slice as
// GeoTIFF in UTM, the cave's outline at a depth as GeoJSON or KML.

#include <filesystem>
#include <optional>
#include <string>

#include "cavemap/mapping/octree_map.hpp"
#include "georef_options.hpp"

namespace cavemap::tools::geo {

struct GeorefExport {
  std::filesystem::path output;
  std::string format;  // plan-tiff, slice-tiff, outline-geojson, outline-kml
  CrsOptions crs;
  double threshold = 0.5;         // occupied: probability above this
  std::optional<double> depth_m;  // slice-tiff, outline
  std::optional<double> pixel_m;  // GeoTIFF; default the map's resolution
};

// Throws CommandError; returns the exit code.
int run_georef_export(const mapping::MapSnapshot& map, const GeorefExport& options);

}  // namespace cavemap::tools::geo
