#include "cavemap/mapping/geo/projected_raster.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include <fmt/format.h>

namespace cavemap::mapping::geo {

std::optional<std::size_t> LocalGrid::index_of(double x, double y) const {
  const double c = std::floor((x - x0) / pixel_m);
  const double r = std::floor((y - y0) / pixel_m);
  if (!(c >= 0 && r >= 0 && c < width && r < height)) return std::nullopt;
  return static_cast<std::size_t>(r) * static_cast<std::size_t>(width) +
         static_cast<std::size_t>(c);
}

tl::expected<ProjectedGrid, std::string> grid_over(const ProjectedFrame& frame,
                                                   const LocalGrid& local, double z, double pixel_m,
                                                   std::uint64_t max_pixels) {
  if (!(pixel_m > 0.0) || !std::isfinite(pixel_m)) {
    return tl::unexpected(fmt::format("pixel size {} is not a positive number", pixel_m));
  }
  if (local.width <= 0 || local.height <= 0) return tl::unexpected(std::string("nothing to draw"));
  double e_lo = std::numeric_limits<double>::infinity(), e_hi = -e_lo;
  double n_lo = e_lo, n_hi = -e_lo;
  // The edges of a local box project to very nearly straight lines (the curvature over a few
  // kilometres is millimetres), so its corners bound it; half a pixel more on each side covers
  // the rest.
  const double x1 = local.x0 + local.width * local.pixel_m;
  const double y1 = local.y0 + local.height * local.pixel_m;
  for (const Vec3 corner : {Vec3{local.x0, local.y0, z}, Vec3{x1, local.y0, z},
                            Vec3{local.x0, y1, z}, Vec3{x1, y1, z}}) {
    const auto g = frame.to_projected(corner);
    if (!g) {
      return tl::unexpected(
          fmt::format("the map's corner ({:.1f}, {:.1f}) m cannot be projected "
                      "in {}",
                      corner.x, corner.y, frame.name()));
    }
    e_lo = std::min(e_lo, g->x);
    e_hi = std::max(e_hi, g->x);
    n_lo = std::min(n_lo, g->y);
    n_hi = std::max(n_hi, g->y);
  }
  ProjectedGrid out;
  out.pixel_m = pixel_m;
  out.west = std::floor((e_lo - pixel_m / 2) / pixel_m) * pixel_m;
  out.north = std::ceil((n_hi + pixel_m / 2) / pixel_m) * pixel_m;
  const double w = std::ceil((e_hi + pixel_m / 2 - out.west) / pixel_m);
  const double h = std::ceil((out.north - (n_lo - pixel_m / 2)) / pixel_m);
  if (w * h > static_cast<double>(max_pixels) || w > 1e9 || h > 1e9) {
    return tl::unexpected(
        fmt::format("a raster of {:.0f} x {:.0f} pixels of {} m is over the "
                    "limit of {} pixels: choose a larger pixel",
                    w, h, pixel_m, max_pixels));
  }
  out.width = static_cast<int>(w);
  out.height = static_cast<int>(h);
  return out;
}

void resample(const ProjectedFrame& frame, const ProjectedGrid& out, const LocalGrid& local,
              double z,
              const std::function<void(std::size_t out_index, std::size_t local_index)>& f) {
  for (int r = 0; r < out.height; ++r) {
    const double n = out.north - (r + 0.5) * out.pixel_m;
    for (int c = 0; c < out.width; ++c) {
      const double e = out.west + (c + 0.5) * out.pixel_m;
      const auto p = frame.to_local({e, n, z});
      if (!p) continue;
      if (const auto i = local.index_of(p->x, p->y)) {
        f(static_cast<std::size_t>(r) * static_cast<std::size_t>(out.width) +
              static_cast<std::size_t>(c),
          *i);
      }
    }
  }
}

}  // namespace cavemap::mapping::geo
