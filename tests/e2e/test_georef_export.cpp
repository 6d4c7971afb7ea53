// `cavemap export` for GIS on a map of known walls (docs/georeferencing.md), read back with
// GDAL/OGR's own tools and CloudCompare: a 25 m × 50 m basin anchored off Gozo, walls one cell
// thick from the surface down to a floor at 5.3 m, one layer of known open water inside. Where
// the wall truly is comes from the map's definition (the anchor and the local frame) and PROJ
// (gdaltransform, gdallocationinfo -wgs84), never from cavemap's own UTM code.

#include <gtest/gtest.h>

#include <GeographicLib/LocalCartesian.hpp>

#include "cavemap/mapping/map_file.hpp"
#include "cavemap/mapping/octree_map.hpp"
#include "georef_checks.hpp"

using namespace cavemap;
namespace fs = std::filesystem;
namespace gr = cavemap::test::georef;

namespace {

constexpr double kLat = 36.0455, kLon = 14.1945, kMsl = 38.4;  // MSL 38.4 m above WGS84
constexpr double kRes = 0.1;
constexpr int kEpsg = 32633;
constexpr std::uint8_t kWall = 230, kWater = 50;

struct Basin {
  test::TempDir dir;
  fs::path map = dir / "basin.cvm";
  Basin() {
    mapping::OctreeMap m(mapping::MapParams{kRes, {}, mapping::GeoAnchor{kLat, kLon, kMsl}});
    for (int y = 0; y < 500; ++y) {
      for (int z = -53; z < 0; ++z) {
        m.set({0, y, z}, kWall);
        m.set({249, y, z}, kWall);
      }
      for (int x = 1; x < 249; ++x) {
        if (x >= 100 && x < 150 && y >= 400 && y < 450) continue;  // never seen
        m.set({x, y, -53}, kWall);                                 // the floor
        m.set({x, y, -30}, kWater);                                // open water seen at 2.95 m
      }
    }
    auto saved = mapping::save_map(m.snapshot(), map);
    EXPECT_TRUE(saved) << saved.error();
  }
  // WGS84 longitude and latitude of a local point (the map's own frame).
  static std::array<double, 3> geodetic(double x, double y, double z) {
    const GeographicLib::LocalCartesian frame(kLat, kLon, kMsl);
    double lat = 0, lon = 0, h = 0;
    frame.Reverse(x, y, z, lat, lon, h);
    return {lon, lat, h};
  }
};

// The east wall's cell at 25 m north and 2.55 m down: its centre, a known wall point.
constexpr double kWx = 24.95, kWy = 25.05, kWz = -2.55;

}  // namespace

TEST(GeorefExport, PlanViewGeoTiffPutsTheWallWithinACellOfItsUtmPosition) {
  CAVEMAP_REQUIRE_TOOL(gr::kGdalinfo, "gdal-bin");
  Basin b;
  const fs::path tif = b.dir / "plan.tif";
  test::run_cavemap({"export", "--map", b.map.string(), "-o", tif.string()}, b.dir / "export.out");
  auto info_text = gr::run_tool({gr::kGdalinfo, "-json", tif.string()}, b.dir / "gdalinfo.out");
  ASSERT_TRUE(info_text);
  const auto info = nlohmann::json::parse(*info_text);
  EXPECT_NE(info["coordinateSystem"]["wkt"].get<std::string>().find("WGS 84 / UTM zone 33N"),
            std::string::npos);
  EXPECT_NE(info["coordinateSystem"]["wkt"].get<std::string>().find("ID[\"EPSG\",32633]"),
            std::string::npos);
  EXPECT_DOUBLE_EQ(info["geoTransform"][1].get<double>(), kRes);
  EXPECT_DOUBLE_EQ(info["geoTransform"][5].get<double>(), -kRes);
  ASSERT_EQ(info["bands"].size(), 3u);
  EXPECT_EQ(info["bands"][2]["description"], "occupied cells in the column");
  EXPECT_DOUBLE_EQ(info["bands"][0]["noDataValue"].get<double>(), -9999.0);
  // The extent holds the basin: 25 m × 50 m turned by the convergence, plus a pixel around.
  const int w = info["size"][0].get<int>(), h = info["size"][1].get<int>();
  EXPECT_GE(w, 250);
  EXPECT_LE(w, 250 + 50 * 0.0083 / kRes + 4);
  EXPECT_GE(h, 500);
  EXPECT_LE(h, 500 + 25 * 0.0083 / kRes + 4);

  // The wall point's UTM position by PROJ; the pixel there, or one of its eight neighbours,
  // is the wall's column: 53 occupied cells from 0.05 m to 5.25 m down.
  const auto g = Basin::geodetic(kWx, kWy, kWz);
  const auto p = gr::proj_utm(g[0], g[1], kEpsg, b.dir.path());
  ASSERT_TRUE(p);
  bool found = false;
  const auto around = gr::raster_values(tif, gr::neighbourhood(*p, kRes), 3, b.dir.path());
  ASSERT_EQ(around.size(), 9u);
  for (const auto& v : around) {
    if (v[2] == 53.0 && !found) {
      found = true;
      EXPECT_NEAR(v[0], -5.25, 1e-3);  // deepest: the floor's layer
      EXPECT_NEAR(v[1], -0.05, 1e-3);  // shallowest: the top cell
    }
  }
  EXPECT_TRUE(found) << "no wall column within one cell of " << p->easting << " " << p->northing;
  // A metre inside: known, one occupied cell (the floor); where the sonar never looked, nodata.
  const auto inside = Basin::geodetic(kWx - 1.0, kWy, 0);
  const auto pi = gr::proj_utm(inside[0], inside[1], kEpsg, b.dir.path());
  const auto vi = gr::raster_values(tif, *pi, 3, b.dir.path());
  ASSERT_EQ(vi.size(), 3u);
  EXPECT_EQ(vi[2], 1.0) << "the floor only";
  EXPECT_NEAR(vi[0], -5.25, 1e-3);
  const auto outside = Basin::geodetic(12.5, 42.5, 0);
  const auto po = gr::proj_utm(outside[0], outside[1], kEpsg, b.dir.path());
  const auto vo = gr::raster_values(tif, *po, 3, b.dir.path());
  ASSERT_EQ(vo.size(), 3u);
  EXPECT_EQ(vo[0], -9999.0);
  EXPECT_EQ(vo[2], -9999.0);
}

TEST(GeorefExport, SliceGeoTiffAndOutlineAtADepthLandOnTheWall) {
  CAVEMAP_REQUIRE_TOOL(gr::kGdalinfo, "gdal-bin");
  Basin b;
  const fs::path tif = b.dir / "slice.tif";
  test::run_cavemap({"export", "--map", b.map.string(), "-o", tif.string(), "--depth", "2.95"},
                    b.dir / "export.out");
  // gdallocationinfo -wgs84: GDAL turns the longitude and latitude into the raster's CRS itself.
  const auto g = Basin::geodetic(kWx, kWy, -2.95);
  auto out = gr::run_tool({"/usr/bin/gdallocationinfo", "-valonly", "-wgs84", tif.string(),
                           gr::fmt_double(g[0]), gr::fmt_double(g[1])},
                          b.dir / "loc.out");
  ASSERT_TRUE(out);
  // At the wall point itself: the wall, or open water beside it, never nodata.
  const double at_wall = std::stod(*out);
  EXPECT_TRUE(at_wall > 0.9 || at_wall < 0.2) << at_wall;
  // Within one cell of its UTM position (PROJ's), the wall.
  const auto p = gr::proj_utm(g[0], g[1], kEpsg, b.dir.path());
  ASSERT_TRUE(p);
  double most = 0.0;
  const auto around = gr::raster_values(tif, gr::neighbourhood(*p, kRes), 1, b.dir.path());
  ASSERT_EQ(around.size(), 9u);
  for (const auto& v : around) most = std::max(most, v[0]);
  EXPECT_GT(most, 0.9);
  const auto water = Basin::geodetic(12.5, 25.0, -2.95);
  out = gr::run_tool({"/usr/bin/gdallocationinfo", "-valonly", "-wgs84", tif.string(),
                      gr::fmt_double(water[0]), gr::fmt_double(water[1])},
                     b.dir / "loc.out");
  ASSERT_TRUE(out);
  EXPECT_LT(std::stod(*out), 0.2);
  EXPECT_GE(std::stod(*out), 0.0) << "open water is known";

  for (const char* name : {"outline.geojson", "outline.kml"}) {
    const fs::path file = b.dir / name;
    test::run_cavemap({"export", "--map", b.map.string(), "-o", file.string(), "--depth", "2.55"},
                      b.dir / "export.out");
    EXPECT_EQ(gr::ogr_feature_count(file, std::nullopt, b.dir.path()), 1) << name;
    // The outline passes within a cell of the wall point, and nowhere near a point 5 m off.
    const double dlat = kRes / 111'320.0, dlon = kRes / (111'320.0 * std::cos(kLat * M_PI / 180));
    const auto w = Basin::geodetic(kWx, kWy, kWz);
    EXPECT_EQ(gr::ogr_feature_count(
                  file, std::array<double, 4>{w[0] - dlon, w[1] - dlat, w[0] + dlon, w[1] + dlat},
                  b.dir.path()),
              1)
        << name;
    const auto far = Basin::geodetic(kWx + 5.0, kWy, kWz);
    EXPECT_EQ(
        gr::ogr_feature_count(
            file, std::array<double, 4>{far[0] - dlon, far[1] - dlat, far[0] + dlon, far[1] + dlat},
            b.dir.path()),
        0)
        << name;
  }
}

TEST(GeorefExport, UtmPlyLoadsInCloudCompareWithItsShiftAndXyzHasAPrj) {
  CAVEMAP_REQUIRE_TOOL(gr::kGdalinfo, "gdal-bin");
  CAVEMAP_REQUIRE_TOOL(gr::kCloudCompare, "cloudcompare");
  Basin b;
  const fs::path ply = b.dir / "basin.ply";
  test::run_cavemap({"export", "--map", b.map.string(), "-o", ply.string(), "--crs", "utm"},
                    b.dir / "export.out");
  const auto prj = test::read_file(b.dir / "basin.prj");
  EXPECT_NE(prj.find("WGS_1984_UTM_Zone_33N"), std::string::npos) << prj;
  const auto shift = gr::ply_global_shift(ply);
  ASSERT_TRUE(shift);
  EXPECT_EQ((*shift)[0], -427000.0);
  EXPECT_EQ((*shift)[1], -3989000.0);
  const auto pts = gr::cloudcompare_points(ply, *shift, b.dir.path());
  // Walls (2 × 500 × 53) and floor (248 × 500 less the unseen 50 × 50), one point each.
  ASSERT_EQ(pts.size(), 2u * 500 * 53 + 248 * 500 - 50 * 50)
      << test::read_file(b.dir / "cloudcompare.out");
  const auto g = Basin::geodetic(kWx, kWy, kWz);
  const auto p = gr::proj_utm(g[0], g[1], kEpsg, b.dir.path());
  ASSERT_TRUE(p);
  double best = std::numeric_limits<double>::infinity();
  for (const auto& q : pts) {
    best = std::min(best, std::hypot(q[0] - p->easting, q[1] - p->northing, q[2] - kWz));
  }
  // The wall point is a cell centre: CloudCompare has it to its printed precision, 0.1 mm
  // (and one cell is the bound the export promises).
  EXPECT_LT(best, 0.002);

  const fs::path xyz = b.dir / "basin.xyz";
  fs::remove(b.dir / "basin.prj");
  test::run_cavemap({"export", "--map", b.map.string(), "-o", xyz.string(), "--epsg", "32633"},
                    b.dir / "export.out");
  EXPECT_NE(test::read_file(b.dir / "basin.prj").find("UTM_Zone_33N"), std::string::npos);
}

TEST(GeorefExport, ErrorsNameWhatIsWrong) {
  Basin b;
  std::string out = test::run_cavemap(
      {"export", "--map", b.map.string(), "-o", (b.dir / "x.tif").string(), "--epsg", "4326"},
      b.dir / "export.out", 1);
  EXPECT_NE(out.find("EPSG:4326 is not WGS 84 / UTM or UPS"), std::string::npos) << out;
  out = test::run_cavemap({"export", "--map", b.map.string(), "-o", (b.dir / "x.geojson").string()},
                          b.dir / "export.out", 1);
  EXPECT_NE(out.find("an outline needs --depth"), std::string::npos) << out;
  out = test::run_cavemap({"export", "--map", b.map.string(), "-o", (b.dir / "x.tif").string(),
                           "--format", "slice-tiff", "--depth", "40"},
                          b.dir / "export.out", 1);
  EXPECT_NE(out.find("outside the map"), std::string::npos) << out;
  out = test::run_cavemap(
      {"export", "--map", b.map.string(), "-o", (b.dir / "x.bt").string(), "--crs", "utm"},
      b.dir / "export.out", 1);
  EXPECT_NE(out.find("--crs utm is for PLY and XYZ"), std::string::npos) << out;
  out = test::run_cavemap(
      {"export", "--map", b.map.string(), "-o", (b.dir / "x.ply").string(), "--depth", "3"},
      b.dir / "export.out", 1);
  EXPECT_NE(out.find("--depth and --pixel are for the GeoTIFF"), std::string::npos) << out;
  // A map without an anchor cannot be georeferenced.
  mapping::OctreeMap lost;
  lost.set({1, 1, 1}, kWall);
  ASSERT_TRUE(mapping::save_map(lost.snapshot(), b.dir / "lost.cvm"));
  out = test::run_cavemap(
      {"export", "--map", (b.dir / "lost.cvm").string(), "-o", (b.dir / "lost.tif").string()},
      b.dir / "export.out", 1);
  EXPECT_NE(out.find("no geodetic anchor"), std::string::npos) << out;
  EXPECT_FALSE(fs::exists(b.dir / "lost.tif"));
}
