#pragma once
// Features (a track, an outline) into a GeoJSON or KML file through GDAL's OGR drivers, so the
// files are what QGIS, Google Earth and ogrinfo expect without cavemap writing either format by
// hand.
//
// GeoJSON in WGS84 follows RFC 7946 (longitude, latitude, height; no "crs" member); GeoJSON in a
// projected CRS carries GDAL's "crs" member naming it, which QGIS and OGR read. KML is always
// WGS84 longitude and latitude (Google Earth's only CRS); heights go along as the third
// coordinate and Google Earth draws the features on the surface.

#include <filesystem>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include <ogr_geometry.h>
#include <tl/expected.hpp>

namespace cavemap::tools::geo {

enum class VectorFormat { geojson, kml };

struct Feature {
  std::unique_ptr<OGRGeometry>
      geometry;  // in the file's CRS: x longitude / easting, y latitude / northing
  std::vector<std::pair<std::string, std::string>> text;
  std::vector<std::pair<std::string, double>> numbers;
};

inline constexpr int kWgs84Epsg = 4326;

// `epsg` is 4326 for WGS84 (and always for KML). Every feature has the same fields, in the
// same order. Written to a temporary beside `path`, renamed when complete.
[[nodiscard]] tl::expected<void, std::string> write_vector(const std::filesystem::path& path,
                                                           VectorFormat format, int epsg,
                                                           const std::string& layer,
                                                           const std::vector<Feature>& features);

}  // namespace cavemap::tools::geo
