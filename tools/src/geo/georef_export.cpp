#include "georef_export.hpp"

#include <cmath>
#include <cstdio>
#include <limits>

#include <fmt/format.h>

#include "../subcommands.hpp"
#include "cavemap/mapping/geo/plan_view.hpp"
#include "cavemap/mapping/map_slice.hpp"
#include "geometry_transform.hpp"
#include "geotiff.hpp"
#include "outline.hpp"
#include "vector_file.hpp"

namespace cavemap::tools::geo {
namespace {

namespace mg = mapping::geo;

constexpr std::uint64_t kMaxPixels = std::uint64_t{1} << 26;  // 64 M pixels, 256 MiB a band
constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();

std::map<std::string, std::string> common_metadata(const mapping::MapSnapshot& map,
                                                   const mg::ProjectedFrame& frame) {
  const auto& a = *map.params().anchor;
  return {{"CAVEMAP_MAP_VERSION", std::to_string(map.version())},
          {"CAVEMAP_RESOLUTION_M", fmt::format("{}", map.resolution())},
          {"CAVEMAP_ANCHOR", fmt::format("lat {:.9f} lon {:.9f} ellipsoidal height {:.3f} m",
                                         a.lat_deg, a.lon_deg, a.height_m)},
          {"CAVEMAP_HEIGHTS", "metres above mean sea level (the geoid at the anchor)"},
          {"CAVEMAP_CRS", frame.name()}};
}

double pixel_of(const mapping::MapSnapshot& map, const GeorefExport& o) {
  return o.pixel_m.value_or(map.resolution());
}

void report(const GeorefExport& o, const GeoRaster& r, const mg::ProjectedFrame& frame) {
  std::fprintf(stderr, "%s: %d x %d pixels of %g m, EPSG:%d %s, origin %.3f %.3f\n",
               o.output.c_str(), r.grid.width, r.grid.height, r.grid.pixel_m, frame.epsg(),
               frame.name().c_str(), r.grid.west, r.grid.north);
}

int plan_tiff(const mapping::MapSnapshot& map, const GeorefExport& o,
              const mg::ProjectedFrame& frame) {
  auto cols = mg::plan_columns(map, o.threshold, kMaxPixels);
  if (!cols) throw CommandError(cols.error());
  auto grid = mg::grid_over(frame, cols->grid, 0.0, pixel_of(map, o), kMaxPixels);
  if (!grid) throw CommandError(grid.error());
  const std::size_t n =
      static_cast<std::size_t>(grid->width) * static_cast<std::size_t>(grid->height);
  GeoRaster r;
  r.grid = *grid;
  r.epsg = frame.epsg();
  r.metadata = common_metadata(map, frame);
  r.metadata["CAVEMAP_OCCUPIED"] = fmt::format("probability > {}", o.threshold);
  r.bands = {
      {"deepest occupied cell: height above mean sea level", "m", std::vector<float>(n, kNaN)},
      {"shallowest occupied cell: height above mean sea level", "m", std::vector<float>(n, kNaN)},
      {"occupied cells in the column", "", std::vector<float>(n, kNaN)}};
  // Heights on the grid: the local z of the cell centre less the tangent plane's drop there.
  mg::resample(frame, *grid, cols->grid, 0.0, [&](std::size_t out, std::size_t in) {
    if (cols->known[in] == 0) return;
    r.bands[2].values[out] = static_cast<float>(cols->occupied[in]);
    if (cols->occupied[in] == 0) return;
    const std::size_t c = in % static_cast<std::size_t>(cols->grid.width);
    const std::size_t row = in / static_cast<std::size_t>(cols->grid.width);
    const double x = cols->grid.x0 + (static_cast<double>(c) + 0.5) * cols->grid.pixel_m;
    const double y = cols->grid.y0 + (static_cast<double>(row) + 0.5) * cols->grid.pixel_m;
    r.bands[0].values[out] = static_cast<float>(
        frame.to_geodetic({x, y, static_cast<double>(cols->deepest_z[in])}).height_m);
    r.bands[1].values[out] = static_cast<float>(
        frame.to_geodetic({x, y, static_cast<double>(cols->shallowest_z[in])}).height_m);
  });
  if (auto w = write_geotiff(o.output, r); !w) throw CommandError(w.error());
  report(o, r, frame);
  return 0;
}

int slice_tiff(const mapping::MapSnapshot& map, const GeorefExport& o,
               const mg::ProjectedFrame& frame) {
  if (!o.depth_m) throw CommandError("a slice GeoTIFF needs --depth (metres below the surface)");
  mapping::SliceRequest req;
  req.axis = mapping::SliceAxis::z;
  req.position_m = -*o.depth_m;
  req.max_pixels = kMaxPixels;
  auto slice = mapping::extract_slice(map, req);
  if (!slice) throw CommandError(fmt::format("depth {} m: {}", *o.depth_m, slice.error()));
  const mg::LocalGrid local{slice->origin_u, slice->origin_v, slice->pixel_m, slice->width,
                            slice->height};
  const double z = (slice->layer + 0.5) * map.resolution();
  auto grid = mg::grid_over(frame, local, z, pixel_of(map, o), kMaxPixels);
  if (!grid) throw CommandError(grid.error());
  const std::size_t n =
      static_cast<std::size_t>(grid->width) * static_cast<std::size_t>(grid->height);
  GeoRaster r;
  r.grid = *grid;
  r.epsg = frame.epsg();
  r.metadata = common_metadata(map, frame);
  r.metadata["CAVEMAP_SLICE"] =
      fmt::format("depth {} m: the cell layer z {} .. {} m", *o.depth_m,
                  slice->layer * map.resolution(), (slice->layer + 1) * map.resolution());
  r.bands = {{fmt::format("occupancy probability at {} m depth", *o.depth_m), "",
              std::vector<float>(n, kNaN)}};
  mg::resample(frame, *grid, local, z, [&](std::size_t out, std::size_t in) {
    const std::uint8_t v = slice->cells[in];
    if (v != mapping::kUnknownCell) {
      r.bands[0].values[out] = static_cast<float>(map.scale().probability(v));
    }
  });
  if (auto w = write_geotiff(o.output, r); !w) throw CommandError(w.error());
  report(o, r, frame);
  return 0;
}

int outline(const mapping::MapSnapshot& map, const GeorefExport& o,
            const mg::ProjectedFrame& frame) {
  if (!o.depth_m) throw CommandError("an outline needs --depth (metres below the surface)");
  const bool kml = o.format == "outline-kml";
  const std::string crs = chosen_crs(o.crs, "wgs84");
  if (crs != "wgs84" && crs != "utm") throw CommandError("--crs is wgs84 or utm for an outline");
  if (kml && crs != "wgs84") throw CommandError("KML is WGS84 only: leave out --crs");
  auto shape = outline_at_depth(map, *o.depth_m, o.threshold);
  if (!shape) throw CommandError(shape.error());
  const bool wgs84 = crs == "wgs84";
  const VectorCoordinates coordinates = kml     ? VectorCoordinates::kml_wgs84
                                        : wgs84 ? VectorCoordinates::geojson_wgs84
                                                : VectorCoordinates::projected;
  const bool ok = transform_points(
      *shape->polygons, [&](mapping::Vec3 p) { return vector_point(frame, p, coordinates); });
  if (!ok) throw CommandError(fmt::format("the outline cannot be projected in {}", frame.name()));
  std::vector<Feature> features(1);
  const std::size_t parts = static_cast<std::size_t>(shape->polygons->getNumGeometries());
  features[0].geometry = std::move(shape->polygons);
  features[0].text = {{"name", fmt::format("cave outline at {} m", *o.depth_m)}};
  features[0].numbers = {{"depth_m", *o.depth_m},
                         {"layer_z_m", shape->layer_z_m},
                         {"cells", static_cast<double>(shape->cells)},
                         {"area_m2", shape->area_m2}};
  auto w = write_vector(o.output, kml ? VectorFormat::kml : VectorFormat::geojson,
                        wgs84 ? kWgs84Epsg : frame.epsg(), "outline", features);
  if (!w) throw CommandError(w.error());
  std::fprintf(stderr, "%s: %zu polygons, %llu occupied cells at %g m depth, %s\n",
               o.output.c_str(), parts, static_cast<unsigned long long>(shape->cells), *o.depth_m,
               wgs84 ? "WGS84" : frame.name().c_str());
  return 0;
}

}  // namespace

int run_georef_export(const mapping::MapSnapshot& map, const GeorefExport& o) {
  const mg::ProjectedFrame frame = projected_frame(o.crs, map.params().anchor);
  if (o.format == "plan-tiff" || o.format == "slice-tiff") {
    const std::string crs = chosen_crs(o.crs, "utm");
    if (crs != "utm") throw CommandError("a GeoTIFF is in UTM (--epsg chooses the zone)");
    return o.format == "plan-tiff" ? plan_tiff(map, o, frame) : slice_tiff(map, o, frame);
  }
  return outline(map, o, frame);
}

}  // namespace cavemap::tools::geo
