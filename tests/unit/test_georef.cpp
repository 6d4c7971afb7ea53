// The map in a projected CRS (docs/georeferencing.md): the UTM frame against coordinates PROJ
// computed independently (gdaltransform, EPSG:4326 to the zone), the zone and EPSG rules and
// their errors, the global shift, the north-up grid and its resampling, the plan view's
// columns, and the PLY and XYZ exports in UTM.

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <sstream>

#include "cavemap/mapping/geo/plan_view.hpp"
#include "cavemap/mapping/geo/projected_frame.hpp"
#include "cavemap/mapping/geo/projected_raster.hpp"
#include "cavemap/mapping/map_export.hpp"

using namespace cavemap;
using namespace cavemap::mapping;

namespace {

// Reference points: `echo LON LAT | gdaltransform -s_srs EPSG:4326 -t_srs EPSG:N -output_xy`
// (GDAL 3.6.2, PROJ 9.1.1): an implementation independent of GeographicLib's.
struct Reference {
  double lat, lon;
  int epsg;
  double easting, northing;
};
constexpr Reference kGozo{36.0455, 14.1945, 32633, 427443.183817081, 3989295.2116247};
constexpr Reference kPrinceton{40.3454, -74.6517, 32618, 529580.473718656, 4466152.59428909};
constexpr Reference kSydney{-33.8688, 151.2093, 32756, 334368.633648097, 6250948.34538501};
constexpr Reference kNearPole{89.5, 0.5, 32661, 2000484.42958433, 1944489.86784871};

geo::ProjectedFrame frame_at(const Reference& r, double height = 0.0,
                             std::optional<int> epsg = {}) {
  auto f = geo::ProjectedFrame::create({r.lat, r.lon, height}, epsg);
  EXPECT_TRUE(f) << f.error();
  return std::move(*f);
}

}  // namespace

TEST(ProjectedFrame, TheAnchorsZoneAndCoordinatesAgreeWithProjToAMillimetre) {
  for (const Reference& r : {kGozo, kPrinceton, kSydney, kNearPole}) {
    const auto f = frame_at(r);
    EXPECT_EQ(f.epsg(), r.epsg) << r.lat;
    EXPECT_NEAR(f.anchor_projected().x, r.easting, 1e-3) << r.epsg;
    EXPECT_NEAR(f.anchor_projected().y, r.northing, 1e-3) << r.epsg;
    // Any point, by its geodetic coordinates, likewise.
    const auto g = f.to_projected(pose::Geodetic{r.lat, r.lon, 12.0});
    ASSERT_TRUE(g);
    EXPECT_NEAR(g->x, r.easting, 1e-3);
    EXPECT_NEAR(g->z, 12.0, 1e-12);
  }
  EXPECT_EQ(frame_at(kGozo).name(), "WGS 84 / UTM zone 33N");
  EXPECT_EQ(frame_at(kSydney).name(), "WGS 84 / UTM zone 56S");
  EXPECT_EQ(frame_at(kNearPole).name(), "WGS 84 / UPS North (E,N)");
}

TEST(ProjectedFrame, LocalPointsMapExactlyAndBack) {
  // The local frame's origin is mean sea level at the anchor: an ellipsoidal height of 38.4 m.
  const auto f = frame_at(kGozo, 38.4);
  const auto origin = f.to_projected(Vec3{0, 0, 0});
  ASSERT_TRUE(origin);
  EXPECT_NEAR(origin->x, kGozo.easting, 1e-3);
  EXPECT_NEAR(origin->z, 0.0, 1e-6) << "heights above mean sea level, not the ellipsoid";
  for (const Vec3 p : {Vec3{100, 50, -10}, Vec3{-2500, 4000, -30}, Vec3{0.05, -0.05, -0.05}}) {
    const auto g = f.to_projected(p);
    ASSERT_TRUE(g);
    const auto back = f.to_local(*g);
    ASSERT_TRUE(back);
    EXPECT_NEAR(back->x, p.x, 1e-6);
    EXPECT_NEAR(back->y, p.y, 1e-6);
    EXPECT_NEAR(back->z, p.z, 1e-6);
  }
  // Grid distances are local distances reduced to the ellipsoid (mean sea level is 38.4 m
  // above it here: 6 ppm) times the grid's scale, and the local east axis is turned from grid
  // east by the convergence (Gozo is west of zone 33's meridian: negative).
  const auto e = f.to_projected(Vec3{100, 0, 0});
  const double d = std::hypot(e->x - origin->x, e->y - origin->y);
  EXPECT_NEAR(d, 100.0 * f.scale() * 6371000.0 / (6371000.0 + 38.4), 1e-5);
  EXPECT_LT(f.convergence_deg(), 0.0);
  EXPECT_NEAR(std::atan2(e->y - origin->y, e->x - origin->x) * 180.0 / M_PI, f.convergence_deg(),
              1e-4);
  // 1 km away the tangent plane lies 8 cm above the ellipsoid: the height says so.
  EXPECT_NEAR(f.to_projected(Vec3{1000, 0, 0})->z, 0.078, 0.002);
}

TEST(ProjectedFrame, EpsgCodesChooseTheZoneAndWrongOnesAreNamed) {
  const auto forced = frame_at(kGozo, 0.0, 32633);
  EXPECT_EQ(forced.zone(), 33);
  // An EPSG code that is not WGS 84 UTM/UPS.
  auto bad = geo::ProjectedFrame::create({kGozo.lat, kGozo.lon, 0}, 4326);
  ASSERT_FALSE(bad);
  EXPECT_NE(bad.error().find("EPSG:4326 is not WGS 84 / UTM or UPS"), std::string::npos);
  // A zone the anchor is too far from for a conformal projection to be any good.
  bad = geo::ProjectedFrame::create({kGozo.lat, kGozo.lon, 0}, 32640);
  ASSERT_FALSE(bad);
  EXPECT_NE(bad.error().find("cannot be projected in WGS 84 / UTM zone 40N"), std::string::npos);
  // The neighbouring zone works near the boundary (a site astride it keeps one zone).
  auto neighbour = geo::ProjectedFrame::create({36.0, 17.9, 0}, 32634);
  ASSERT_TRUE(neighbour) << neighbour.error();
  EXPECT_LT(neighbour->anchor_projected().x, 500000.0 - 200000.0);
  bad = geo::ProjectedFrame::create({95.0, 0.0, 0.0});
  ASSERT_FALSE(bad);
  EXPECT_NE(bad.error().find("not a position on Earth"), std::string::npos);
}

TEST(ProjectedFrame, TheGlobalShiftIsTheAnchorsKilometreNegated) {
  const Vec3 s = frame_at(kGozo).global_shift();
  EXPECT_EQ(s.x, -427000.0);
  EXPECT_EQ(s.y, -3989000.0);
  EXPECT_EQ(s.z, 0.0);
}

TEST(ProjectedRaster, TheGridCoversTheLocalBoxOnWholePixelsAndResamplesExactly) {
  const auto f = frame_at(kGozo, 38.4);
  const geo::LocalGrid local{-1.0, -2.0, 0.1, 30, 50};  // 3 m × 5 m
  auto grid = geo::grid_over(f, local, 0.0, 0.1, 1 << 20);
  ASSERT_TRUE(grid) << grid.error();
  EXPECT_NEAR(std::remainder(grid->west, 0.1), 0.0, 1e-6);
  EXPECT_NEAR(std::remainder(grid->north, 0.1), 0.0, 1e-6);
  // Turned by about -0.47 degrees, the box needs a few more pixels than 30 × 50.
  EXPECT_GE(grid->width, 30);
  EXPECT_LE(grid->width, 34);
  EXPECT_GE(grid->height, 50);
  EXPECT_LE(grid->height, 54);
  std::size_t hits = 0;
  geo::resample(f, *grid, local, 0.0, [&](std::size_t out, std::size_t in) {
    ++hits;
    const int c = static_cast<int>(out % static_cast<std::size_t>(grid->width));
    const int r = static_cast<int>(out / static_cast<std::size_t>(grid->width));
    const auto p = f.to_local({grid->west + (c + 0.5) * 0.1, grid->north - (r + 0.5) * 0.1, 0.0});
    ASSERT_TRUE(p);
    EXPECT_EQ(local.index_of(p->x, p->y), in);
  });
  // Nearest neighbour at the same pixel size: about one output pixel per local pixel.
  EXPECT_NEAR(static_cast<double>(hits), 1500.0, 60.0);
  auto huge = geo::grid_over(f, local, 0.0, 0.001, 1000);
  ASSERT_FALSE(huge);
  EXPECT_NE(huge.error().find("over the limit"), std::string::npos);
}

TEST(PlanView, ColumnsHoldTheDeepestShallowestAndCountOfOccupiedCells) {
  OctreeMap map(MapParams{0.1, {}, GeoAnchor{kGozo.lat, kGozo.lon, 38.4}});
  const std::uint8_t wall = 220, free_cell = 60;
  for (int z = -50; z <= -10; ++z) map.set({3, 4, z}, wall);  // a column of wall
  map.set({3, 4, 0}, free_cell);
  map.set({5, 4, -20}, free_cell);  // a seen but empty column
  map.set({4, 6, -33}, wall);       // one cell
  const MapSnapshot snap = map.snapshot();
  auto p = geo::plan_columns(snap, 0.5, 1 << 20);
  ASSERT_TRUE(p) << p.error();
  EXPECT_DOUBLE_EQ(p->grid.x0, 0.3);
  EXPECT_DOUBLE_EQ(p->grid.y0, 0.4);
  EXPECT_EQ(p->grid.width, 3);
  EXPECT_EQ(p->grid.height, 3);
  const auto at = [&](double x, double y) { return *p->grid.index_of(x, y); };
  EXPECT_EQ(p->occupied[at(0.35, 0.45)], 41u);
  EXPECT_NEAR(p->deepest_z[at(0.35, 0.45)], -4.95, 1e-6);
  EXPECT_NEAR(p->shallowest_z[at(0.35, 0.45)], -0.95, 1e-6);
  EXPECT_EQ(p->known[at(0.55, 0.45)], 1);
  EXPECT_EQ(p->occupied[at(0.55, 0.45)], 0u);
  EXPECT_TRUE(std::isnan(p->deepest_z[at(0.55, 0.45)]));
  EXPECT_EQ(p->known[at(0.45, 0.45)], 0) << "never seen";
  EXPECT_NEAR(p->deepest_z[at(0.45, 0.65)], -3.25, 1e-6);
  auto limited = geo::plan_columns(snap, 0.5, 4);
  ASSERT_FALSE(limited);
  EXPECT_NE(limited.error().find("more than the limit"), std::string::npos);
  OctreeMap empty;
  EXPECT_FALSE(geo::plan_columns(empty.snapshot(), 0.5, 100));
}

TEST(GeoreferencedPointExport, PlyAndXyzCarryUtmCoordinatesTheCrsAndTheShift) {
  OctreeMap map(MapParams{0.1, {}, GeoAnchor{kGozo.lat, kGozo.lon, 38.4}});
  map.set({10, 20, -30}, 230);
  const MapSnapshot snap = map.snapshot();
  const auto f = frame_at(kGozo, 38.4);
  const auto expected = f.to_projected(center_of({10, 20, -30}, 0.1));
  ASSERT_TRUE(expected);

  std::ostringstream xyz;
  ASSERT_TRUE(write_xyz(snap, xyz, {0.5, &f}));
  double e = 0, n = 0, h = 0, prob = 0;
  std::istringstream(xyz.str()) >> e >> n >> h >> prob;
  EXPECT_NEAR(e, expected->x, 0.0006);
  EXPECT_NEAR(n, expected->y, 0.0006);
  EXPECT_NEAR(h, -2.95, 0.0006);

  std::ostringstream ply;
  ASSERT_TRUE(write_ply(snap, ply, {0.5, &f}));
  const std::string s = ply.str();
  EXPECT_NE(s.find("comment crs EPSG:32633 WGS 84 / UTM zone 33N"), std::string::npos);
  EXPECT_NE(s.find("comment global_shift -427000 -3989000 0"), std::string::npos);
  EXPECT_NE(s.find("property double x\nproperty double y\nproperty double z\n"), std::string::npos);
  const auto body = s.find("end_header\n") + std::strlen("end_header\n");
  ASSERT_EQ(s.size() - body, 3 * 8 + 3 + 4 + 1);
  double xyz_bin[3];
  std::memcpy(xyz_bin, s.data() + body, sizeof xyz_bin);
  EXPECT_DOUBLE_EQ(xyz_bin[0], expected->x);
  EXPECT_DOUBLE_EQ(xyz_bin[1], expected->y);
  EXPECT_DOUBLE_EQ(xyz_bin[2], expected->z);

  // Without an anchor, or at another anchor, there is nothing to georeference with.
  OctreeMap lost;
  lost.set({1, 1, 1}, 230);
  std::ostringstream out;
  auto r = write_ply(lost.snapshot(), out, {0.5, &f});
  ASSERT_FALSE(r);
  EXPECT_NE(r.error().find("no geodetic anchor"), std::string::npos);
  const auto elsewhere = frame_at(kPrinceton);
  r = write_xyz(snap, out, {0.5, &elsewhere});
  ASSERT_FALSE(r);
  EXPECT_NE(r.error().find("not at the map's anchor"), std::string::npos);
}
