#include "vector_file.hpp"

#include <fmt/format.h>
#include <gdal_priv.h>
#include <ogr_spatialref.h>
#include <ogrsf_frmts.h>

#include "gdal_support.hpp"

namespace cavemap::tools::geo {

tl::expected<void, std::string> write_vector(const std::filesystem::path& path, VectorFormat format,
                                             int epsg, const std::string& layer_name,
                                             const std::vector<Feature>& features) {
  init_gdal();
  if (format == VectorFormat::kml && epsg != kWgs84Epsg) {
    return tl::unexpected(std::string("KML holds WGS84 longitude and latitude only"));
  }
  const char* driver_name = format == VectorFormat::geojson ? "GeoJSON" : "KML";
  GDALDriver* driver = GetGDALDriverManager()->GetDriverByName(driver_name);
  if (driver == nullptr) return tl::unexpected(fmt::format("GDAL has no {} driver", driver_name));
  OGRSpatialReference srs;
  if (srs.importFromEPSG(epsg) != OGRERR_NONE) {
    return tl::unexpected(fmt::format("EPSG:{}: {}", epsg, last_gdal_error()));
  }
  srs.SetAxisMappingStrategy(OAMS_TRADITIONAL_GIS_ORDER);

  const std::filesystem::path tmp = path.string() + ".partial";
  std::error_code ec;
  std::filesystem::remove(tmp, ec);
  struct Closer {
    void operator()(GDALDataset* d) const { GDALClose(GDALDataset::ToHandle(d)); }
  };
  std::unique_ptr<GDALDataset, Closer> ds(
      driver->Create(tmp.c_str(), 0, 0, 0, GDT_Unknown, nullptr));
  if (!ds)
    return tl::unexpected(fmt::format("cannot create {}: {}", path.string(), last_gdal_error()));
  // Millimetres: 9 decimals of a degree (0.1 mm), 3 of a metre.
  const std::string precision =
      epsg == kWgs84Epsg ? "COORDINATE_PRECISION=9" : "COORDINATE_PRECISION=3";
  const char* geojson_options[] = {epsg == kWgs84Epsg ? "RFC7946=YES" : "RFC7946=NO",
                                   precision.c_str(), "WRITE_NAME=NO", nullptr};
  OGRLayer* layer = ds->CreateLayer(
      layer_name.c_str(), &srs, wkbUnknown,
      format == VectorFormat::geojson ? const_cast<char**>(geojson_options) : nullptr);
  if (layer == nullptr)
    return tl::unexpected(fmt::format("{}: {}", path.string(), last_gdal_error()));
  if (!features.empty()) {
    for (const auto& [name, value] : features.front().text) {
      OGRFieldDefn f(name.c_str(), OFTString);
      if (layer->CreateField(&f) != OGRERR_NONE) return tl::unexpected(last_gdal_error());
    }
    for (const auto& [name, value] : features.front().numbers) {
      OGRFieldDefn f(name.c_str(), OFTReal);
      if (layer->CreateField(&f) != OGRERR_NONE) return tl::unexpected(last_gdal_error());
    }
  }
  for (const Feature& in : features) {
    OGRFeature out(layer->GetLayerDefn());
    for (const auto& [name, value] : in.text) out.SetField(name.c_str(), value.c_str());
    for (const auto& [name, value] : in.numbers) out.SetField(name.c_str(), value);
    if (in.geometry) out.SetGeometry(in.geometry.get());
    if (layer->CreateFeature(&out) != OGRERR_NONE) {
      return tl::unexpected(fmt::format("{}: {}", path.string(), last_gdal_error()));
    }
  }
  CPLErrorReset();
  GDALClose(GDALDataset::ToHandle(ds.release()));
  if (CPLGetLastErrorType() >= CE_Failure) {
    std::filesystem::remove(tmp, ec);
    return tl::unexpected(fmt::format("{}: {}", path.string(), last_gdal_error()));
  }
  std::filesystem::rename(tmp, path, ec);
  if (ec) return tl::unexpected(fmt::format("cannot write {}: {}", path.string(), ec.message()));
  return {};
}

}  // namespace cavemap::tools::geo
