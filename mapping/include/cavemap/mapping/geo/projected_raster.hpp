#pragma once
// Rasters of the local frame (plan views, horizontal slices) redrawn on a north-up grid of a
// projected CRS, as GIS expects a GeoTIFF (docs/georeferencing.md).
//
// The local frame's axes are turned from the grid's by the meridian convergence, so a local
// raster is not a grid raster with another origin. Each output pixel's centre is taken back
// to the local frame exactly (ProjectedFrame::to_local) and reads the local pixel it falls in
// (nearest neighbour: values are never blended, so a wall stays a wall and "unknown" stays
// unknown). The output grid's lines lie on whole multiples of its pixel size, so rasters of
// the same site at the same pixel size line up in a GIS.

#include <cstdint>
#include <functional>
#include <optional>
#include <string>

#include <tl/expected.hpp>

#include "cavemap/mapping/geo/projected_frame.hpp"

namespace cavemap::mapping::geo {

// A raster in the local frame: pixel (c, r) covers [x0 + c·p, x0 + (c+1)·p) ×
// [y0 + r·p, y0 + (r+1)·p); row 0 is the southernmost.
struct LocalGrid {
  double x0 = 0.0, y0 = 0.0;
  double pixel_m = 0.1;
  int width = 0, height = 0;
  // The pixel holding the local point, if it lies in the grid.
  [[nodiscard]] std::optional<std::size_t> index_of(double x, double y) const;
};

// A north-up raster of the projected CRS: pixel (c, r) covers easting
// [west + c·p, west + (c+1)·p) and northing (north − (r+1)·p, north − r·p]; row 0 is the
// northernmost (GDAL's geotransform: west, p, 0, north, 0, −p).
struct ProjectedGrid {
  double west = 0.0, north = 0.0;
  double pixel_m = 0.1;
  int width = 0, height = 0;
};

// The grid covering `local` on `frame`'s grid (its corners projected at height `z`), with
// pixels of `pixel_m`. An error for a box that cannot be projected or a grid beyond
// `max_pixels`.
[[nodiscard]] tl::expected<ProjectedGrid, std::string> grid_over(const ProjectedFrame& frame,
                                                                 const LocalGrid& local, double z,
                                                                 double pixel_m,
                                                                 std::uint64_t max_pixels);

// Calls f(index into the output, index into `local`) for every output pixel whose centre
// falls in the local grid, in output order (row-major, north row first).
void resample(const ProjectedFrame& frame, const ProjectedGrid& out, const LocalGrid& local,
              double z,
              const std::function<void(std::size_t out_index, std::size_t local_index)>& f);

}  // namespace cavemap::mapping::geo
