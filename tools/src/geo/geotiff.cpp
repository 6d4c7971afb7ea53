#include "geotiff.hpp"

#include <cmath>
#include <memory>

#include <fmt/format.h>
#include <gdal_priv.h>

#include "gdal_support.hpp"

namespace cavemap::tools::geo {

tl::expected<void, std::string> write_geotiff(const std::filesystem::path& path,
                                              const GeoRaster& raster) {
  init_gdal();
  const auto& g = raster.grid;
  const std::size_t n = static_cast<std::size_t>(g.width) * static_cast<std::size_t>(g.height);
  if (raster.bands.empty()) return tl::unexpected(std::string("a raster needs a band"));
  for (const RasterBand& b : raster.bands) {
    if (b.values.size() != n) return tl::unexpected(std::string("band size is not the grid's"));
  }
  GDALDriver* driver = GetGDALDriverManager()->GetDriverByName("GTiff");
  if (driver == nullptr) return tl::unexpected(std::string("GDAL has no GTiff driver"));
  const auto wkt = crs_wkt(raster.epsg, WktFlavour::wkt2);
  if (!wkt) return tl::unexpected(wkt.error());

  const char* options[] = {"COMPRESS=DEFLATE", "PREDICTOR=3", "TILED=YES", nullptr};
  struct Closer {
    void operator()(GDALDataset* d) const { GDALClose(GDALDataset::ToHandle(d)); }
  };
  // A temporary beside the output, renamed when complete: a failed export leaves no torn file.
  const std::filesystem::path tmp = path.string() + ".partial";
  std::unique_ptr<GDALDataset, Closer> ds(driver->Create(tmp.c_str(), g.width, g.height,
                                                         static_cast<int>(raster.bands.size()),
                                                         GDT_Float32, const_cast<char**>(options)));
  if (!ds)
    return tl::unexpected(fmt::format("cannot create {}: {}", path.string(), last_gdal_error()));
  double transform[6] = {g.west, g.pixel_m, 0.0, g.north, 0.0, -g.pixel_m};
  if (ds->SetGeoTransform(transform) != CE_None || ds->SetProjection(wkt->c_str()) != CE_None) {
    return tl::unexpected(
        fmt::format("{}: cannot georeference: {}", path.string(), last_gdal_error()));
  }
  for (const auto& [key, value] : raster.metadata) ds->SetMetadataItem(key.c_str(), value.c_str());
  std::vector<float> row(static_cast<std::size_t>(g.width));
  for (std::size_t b = 0; b < raster.bands.size(); ++b) {
    GDALRasterBand* band = ds->GetRasterBand(static_cast<int>(b + 1));
    band->SetNoDataValue(kNoData);
    band->SetDescription(raster.bands[b].description.c_str());
    if (!raster.bands[b].unit.empty()) band->SetUnitType(raster.bands[b].unit.c_str());
    for (int r = 0; r < g.height; ++r) {
      const float* src = raster.bands[b].values.data() + static_cast<std::size_t>(r) * row.size();
      for (std::size_t c = 0; c < row.size(); ++c) {
        row[c] = std::isnan(src[c]) ? static_cast<float>(kNoData) : src[c];
      }
      if (band->RasterIO(GF_Write, 0, r, g.width, 1, row.data(), g.width, 1, GDT_Float32, 0, 0,
                         nullptr) != CE_None) {
        return tl::unexpected(
            fmt::format("{}: write failed: {}", path.string(), last_gdal_error()));
      }
    }
  }
  // Closing writes the directory; a failure there (a full disk) is the caller's to hear.
  CPLErrorReset();
  GDALClose(GDALDataset::ToHandle(ds.release()));
  std::error_code ec;
  if (CPLGetLastErrorType() >= CE_Failure) {
    std::filesystem::remove(tmp, ec);
    return tl::unexpected(fmt::format("{}: {}", path.string(), last_gdal_error()));
  }
  std::filesystem::rename(tmp, path, ec);
  if (ec) return tl::unexpected(fmt::format("cannot write {}: {}", path.string(), ec.message()));
  return {};
}

}  // namespace cavemap::tools::geo
