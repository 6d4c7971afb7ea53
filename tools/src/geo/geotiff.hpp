#pragma once
// A north-up raster of a projected CRS as a GeoTIFF, through GDAL's GTiff driver: float32
// bands, the CRS and geotransform GIS software reads, deflate compression, and nodata
// (kNoData) wherever a band has no value (NaN in memory).

#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include <tl/expected.hpp>

#include "cavemap/mapping/geo/projected_raster.hpp"

namespace cavemap::tools::geo {

// GDAL's nodata value in every band (the common DEM convention; no cave is 9999 m deep).
inline constexpr double kNoData = -9999.0;

struct RasterBand {
  std::string description;    // shown by gdalinfo and QGIS ("deepest occupied cell")
  std::string unit;           // "m", or empty
  std::vector<float> values;  // grid.width · grid.height, row 0 north; NaN = no value
};

struct GeoRaster {
  mapping::geo::ProjectedGrid grid;
  int epsg = 0;
  std::vector<RasterBand> bands;
  std::map<std::string, std::string> metadata;  // dataset metadata items
};

[[nodiscard]] tl::expected<void, std::string> write_geotiff(const std::filesystem::path& path,
                                                            const GeoRaster& raster);

}  // namespace cavemap::tools::geo
