#include "outline.hpp"

#include <cmath>

#include <fmt/format.h>
#include <gdal_alg.h>
#include <gdal_priv.h>
#include <ogrsf_frmts.h>

#include "cavemap/mapping/map_slice.hpp"
#include "gdal_support.hpp"

namespace cavemap::tools::geo {
namespace {

struct DatasetCloser {
  void operator()(GDALDataset* d) const { GDALClose(GDALDataset::ToHandle(d)); }
};
using Dataset = std::unique_ptr<GDALDataset, DatasetCloser>;

}  // namespace

tl::expected<Outline, std::string> outline_at_depth(const mapping::MapSnapshot& map, double depth_m,
                                                    double threshold) {
  init_gdal();
  mapping::SliceRequest req;
  req.axis = mapping::SliceAxis::z;
  req.position_m = -depth_m;
  req.max_pixels = std::uint64_t{1} << 26;
  auto slice = mapping::extract_slice(map, req);
  if (!slice) return tl::unexpected(fmt::format("depth {} m: {}", depth_m, slice.error()));

  Outline out;
  out.depth_m = depth_m;
  out.layer_z_m = (slice->layer + 0.5) * map.resolution();
  out.polygons = std::make_unique<OGRMultiPolygon>();
  const int w = slice->width, h = slice->height;
  GDALDriver* mem = GetGDALDriverManager()->GetDriverByName("MEM");
  GDALDriver* memory = GetGDALDriverManager()->GetDriverByName("Memory");
  if (mem == nullptr || memory == nullptr) {
    return tl::unexpected(std::string("GDAL has no MEM or Memory driver"));
  }
  Dataset raster(mem->Create("", w, h, 1, GDT_Byte, nullptr));
  if (!raster) return tl::unexpected(last_gdal_error());
  // North row first, as GDAL's rasters run; the slice's row 0 is the southernmost.
  double transform[6] = {
      slice->origin_u, slice->pixel_m, 0.0, slice->origin_v + h * slice->pixel_m, 0.0,
      -slice->pixel_m};
  raster->SetGeoTransform(transform);
  std::vector<std::uint8_t> mask(static_cast<std::size_t>(w) * static_cast<std::size_t>(h), 0);
  for (int r = 0; r < h; ++r) {
    for (int c = 0; c < w; ++c) {
      if (map.scale().probability(slice->at(c, r)) > threshold) {
        mask[static_cast<std::size_t>(h - 1 - r) * static_cast<std::size_t>(w) +
             static_cast<std::size_t>(c)] = 1;
        ++out.cells;
      }
    }
  }
  out.area_m2 = static_cast<double>(out.cells) * slice->pixel_m * slice->pixel_m;
  if (out.cells == 0) return out;
  GDALRasterBand* band = raster->GetRasterBand(1);
  if (band->RasterIO(GF_Write, 0, 0, w, h, mask.data(), w, h, GDT_Byte, 0, 0, nullptr) != CE_None) {
    return tl::unexpected(last_gdal_error());
  }
  Dataset vectors(memory->Create("", 0, 0, 0, GDT_Unknown, nullptr));
  if (!vectors) return tl::unexpected(last_gdal_error());
  OGRLayer* layer = vectors->CreateLayer("outline", nullptr, wkbPolygon, nullptr);
  OGRFieldDefn value("occupied", OFTInteger);
  if (layer == nullptr || layer->CreateField(&value) != OGRERR_NONE) {
    return tl::unexpected(last_gdal_error());
  }
  const char* options[] = {"8CONNECTED=8", nullptr};
  // The band is its own mask: free and unknown cells (0) make no polygon.
  if (GDALPolygonize(band, band, OGRLayer::ToHandle(layer), 0, const_cast<char**>(options), nullptr,
                     nullptr) != CE_None) {
    return tl::unexpected(fmt::format("polygonize: {}", last_gdal_error()));
  }
  layer->ResetReading();
  for (auto& feature : *layer) {
    OGRGeometry* g = feature->GetGeometryRef();
    if (g == nullptr || wkbFlatten(g->getGeometryType()) != wkbPolygon) continue;
    auto* polygon = g->clone()->toPolygon();
    polygon->set3D(TRUE);
    out.polygons->addGeometryDirectly(polygon);
  }
  // The layer's height on every vertex, so the outline sits at its depth in 3-D viewers.
  for (int i = 0; i < out.polygons->getNumGeometries(); ++i) {
    OGRPolygon* p = out.polygons->getGeometryRef(i);
    const auto set_z = [&](OGRLinearRing* ring) {
      for (int k = 0; k < ring->getNumPoints(); ++k) {
        ring->setPoint(k, ring->getX(k), ring->getY(k), out.layer_z_m);
      }
    };
    set_z(p->getExteriorRing());
    for (int k = 0; k < p->getNumInteriorRings(); ++k) set_z(p->getInteriorRing(k));
  }
  return out;
}

}  // namespace cavemap::tools::geo
