#include "gdal_support.hpp"

#include <fstream>
#include <mutex>

#include <cpl_conv.h>
#include <cpl_error.h>
#include <fmt/format.h>
#include <gdal.h>
#include <ogr_spatialref.h>

namespace cavemap::tools::geo {
namespace {

void CPL_STDCALL quiet(CPLErr, CPLErrorNum, const char*) {}

}  // namespace

void init_gdal() {
  static std::once_flag once;
  std::call_once(once, [] {
    CPLSetErrorHandler(quiet);
    GDALAllRegister();
  });
}

std::string last_gdal_error() {
  const char* msg = CPLGetLastErrorMsg();
  return msg != nullptr && *msg != '\0' ? std::string(msg) : std::string("unknown GDAL error");
}

tl::expected<std::string, std::string> crs_wkt(int epsg, WktFlavour flavour) {
  init_gdal();
  OGRSpatialReference srs;
  if (srs.importFromEPSG(epsg) != OGRERR_NONE) {
    return tl::unexpected(
        fmt::format("EPSG:{} is not in PROJ's database: {}", epsg, last_gdal_error()));
  }
  const char* options[] = {
      flavour == WktFlavour::esri_prj ? "FORMAT=WKT1_ESRI" : "FORMAT=WKT2_2019", nullptr};
  char* wkt = nullptr;
  if (srs.exportToWkt(&wkt, options) != OGRERR_NONE || wkt == nullptr) {
    CPLFree(wkt);
    return tl::unexpected(fmt::format("EPSG:{} has no WKT: {}", epsg, last_gdal_error()));
  }
  std::string out(wkt);
  CPLFree(wkt);
  return out;
}

tl::expected<void, std::string> write_prj(const std::filesystem::path& path, int epsg) {
  auto wkt = crs_wkt(epsg, WktFlavour::esri_prj);
  if (!wkt) return tl::unexpected(wkt.error());
  std::ofstream out(path, std::ios::binary);
  out << *wkt << "\n";
  if (!out.flush()) return tl::unexpected(fmt::format("cannot write {}", path.string()));
  return {};
}

}  // namespace cavemap::tools::geo
