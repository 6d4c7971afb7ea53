#include "cavemap/mapping/geo/projected_frame.hpp"

#include <cmath>

#include <fmt/format.h>
#include <GeographicLib/UTMUPS.hpp>

namespace cavemap::mapping::geo {
namespace {

using GeographicLib::UTMUPS;

pose::GeoAnchor pose_anchor(const GeoAnchor& a) {
  pose::GeoAnchor p;
  p.lat_deg = a.lat_deg;
  p.lon_deg = a.lon_deg;
  p.height_m = a.height_m;
  return p;
}

struct GridPoint {
  double x = 0, y = 0, gamma = 0, k = 1;
};

// Forward in a fixed zone and hemisphere; nullopt where GeographicLib refuses (too far from
// the zone, or outside UTM's latitudes).
std::optional<GridPoint> forward(int zone, bool north, double lat, double lon) {
  if (!std::isfinite(lat) || !std::isfinite(lon)) return std::nullopt;
  try {
    GridPoint p;
    int z = 0;
    bool n = true;
    UTMUPS::Forward(lat, lon, z, n, p.x, p.y, p.gamma, p.k, zone);
    // A point across the equator from its zone's hemisphere: the other half's false northing.
    if (n != north) p.y += n ? UTMUPS::UTMShift() : -UTMUPS::UTMShift();
    return p;
  } catch (const std::exception&) {
    return std::nullopt;
  }
}

}  // namespace

ProjectedFrame::ProjectedFrame(const GeoAnchor& anchor, int zone, bool north)
    : local_(pose_anchor(anchor)),
      msl_height_m_(anchor.height_m),
      zone_(zone),
      north_(north),
      epsg_(UTMUPS::EncodeEPSG(zone, north)) {}

tl::expected<ProjectedFrame, std::string> ProjectedFrame::create(const GeoAnchor& anchor,
                                                                 std::optional<int> epsg) {
  if (!std::isfinite(anchor.lat_deg) || !std::isfinite(anchor.lon_deg) ||
      std::abs(anchor.lat_deg) > 90.0 || std::abs(anchor.lon_deg) > 180.0 ||
      !std::isfinite(anchor.height_m)) {
    return tl::unexpected(fmt::format("the anchor ({}, {}) is not a position on Earth",
                                      anchor.lat_deg, anchor.lon_deg));
  }
  int zone = 0;
  bool north = true;
  if (epsg) {
    UTMUPS::DecodeEPSG(*epsg, zone, north);
    if (zone == UTMUPS::INVALID) {
      return tl::unexpected(fmt::format(
          "EPSG:{} is not WGS 84 / UTM or UPS (32601-32660, 32701-32760, 32661, 32761); "
          "reproject the UTM output with ogr2ogr or gdalwarp for other systems",
          *epsg));
    }
  } else {
    try {
      zone = UTMUPS::StandardZone(anchor.lat_deg, anchor.lon_deg);
    } catch (const std::exception& e) {
      return tl::unexpected(fmt::format("no UTM/UPS zone for the anchor: {}", e.what()));
    }
    north = anchor.lat_deg >= 0.0;
  }
  ProjectedFrame f(anchor, zone, north);
  const auto p = forward(zone, north, anchor.lat_deg, anchor.lon_deg);
  if (!p) {
    return tl::unexpected(fmt::format("the anchor ({:.6f}, {:.6f}) cannot be projected in {}",
                                      anchor.lat_deg, anchor.lon_deg, f.name()));
  }
  f.anchor_projected_ = {p->x, p->y, 0.0};
  f.convergence_deg_ = p->gamma;
  f.scale_ = p->k;
  return f;
}

std::string ProjectedFrame::name() const {
  if (zone_ == UTMUPS::UPS) return fmt::format("WGS 84 / UPS {} (E,N)", north_ ? "North" : "South");
  return fmt::format("WGS 84 / UTM zone {}{}", zone_, north_ ? 'N' : 'S');
}

pose::Geodetic ProjectedFrame::to_geodetic(Vec3 local) const {
  pose::Geodetic g = local_.to_geodetic(local);
  g.height_m -= msl_height_m_;
  return g;
}

std::optional<Vec3> ProjectedFrame::to_projected(const pose::Geodetic& g) const {
  const auto p = forward(zone_, north_, g.lat_deg, g.lon_deg);
  if (!p) return std::nullopt;
  return Vec3{p->x, p->y, g.height_m};
}

std::optional<Vec3> ProjectedFrame::to_projected(Vec3 local) const {
  return to_projected(to_geodetic(local));
}

std::optional<Vec3> ProjectedFrame::to_local(Vec3 projected) const {
  if (!std::isfinite(projected.x) || !std::isfinite(projected.y) || !std::isfinite(projected.z)) {
    return std::nullopt;
  }
  try {
    double lat = 0, lon = 0;
    UTMUPS::Reverse(zone_, north_, projected.x, projected.y, lat, lon);
    return local_.to_local({lat, lon, projected.z + msl_height_m_});
  } catch (const std::exception&) {
    return std::nullopt;
  }
}

Vec3 ProjectedFrame::global_shift() const {
  return {-std::floor(anchor_projected_.x / 1000.0) * 1000.0,
          -std::floor(anchor_projected_.y / 1000.0) * 1000.0, 0.0};
}

}  // namespace cavemap::mapping::geo
