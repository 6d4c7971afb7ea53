#pragma once
// What the georeferenced exports take from GDAL (Debian's libgdal-dev) besides the drivers
// themselves: start-up, error messages as values, and a CRS's WKT from the EPSG database
// that PROJ ships, so every file names its CRS the way GIS software reads it.

#include <filesystem>
#include <string>

#include <tl/expected.hpp>

namespace cavemap::tools::geo {

// Registers GDAL's drivers once and routes its messages away from stderr: a failed call's
// message is read with last_gdal_error().
void init_gdal();
[[nodiscard]] std::string last_gdal_error();

enum class WktFlavour {
  wkt2,      // ISO 19162:2019, what GDAL writes into GeoTIFF and GeoJSON
  esri_prj,  // WKT1 as ESRI's .prj files hold it (QGIS, ArcGIS, CloudCompare read it)
};
[[nodiscard]] tl::expected<std::string, std::string> crs_wkt(int epsg, WktFlavour flavour);

// Writes `path` (a .prj sidecar) with the ESRI WKT of the CRS.
[[nodiscard]] tl::expected<void, std::string> write_prj(const std::filesystem::path& path,
                                                        int epsg);

}  // namespace cavemap::tools::geo
