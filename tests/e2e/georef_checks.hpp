#pragma once
// Reading the georeferenced exports back with other people's tools (docs/georeferencing.md):
// GDAL/OGR's command-line programs (gdal-bin: PROJ does the coordinate work, not cavemap's
// GeographicLib) and CloudCompare's command line, headless. Shared by the exports' e2e tests.

#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <limits>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "cavemap/sim/child_process.hpp"
#include "test_support.hpp"

namespace cavemap::test::georef {

inline constexpr const char* kCloudCompare = "/usr/bin/CloudCompare";
inline constexpr const char* kGdalinfo = "/usr/bin/gdalinfo";

inline std::string fmt_double(double v) {
  std::ostringstream o;
  o << std::setprecision(15) << v;
  return o.str();
}

// Runs a program to completion (60 s at most); its stdout and stderr, or nullopt on failure.
inline std::optional<std::string> run_tool(const std::vector<std::string>& argv,
                                           const std::filesystem::path& output,
                                           const std::vector<std::string>& env = {}) {
  std::error_code ec;
  std::filesystem::remove(output, ec);  // the child appends
  auto c = sim::ChildProcess::spawn(argv, env, output);
  if (!c) {
    ADD_FAILURE() << c.error();
    return std::nullopt;
  }
  const auto rc = c->wait_for(std::chrono::seconds(60));
  const std::string out = read_file(output);
  if (rc != std::optional<int>(0)) {
    ADD_FAILURE() << argv.front() << " failed: " << out;
    return std::nullopt;
  }
  return out;
}

// A missing package is a set-up fault: in CI a failure, elsewhere a skip with its name.
#define CAVEMAP_REQUIRE_TOOL(path, package)                                             \
  do {                                                                                  \
    if (!std::filesystem::exists(path)) {                                               \
      if (std::getenv("CI") != nullptr) FAIL() << path << " missing: install " package; \
      GTEST_SKIP() << path << " is not installed (Debian package " package ")";         \
    }                                                                                   \
  } while (0)

struct GridPoint {
  double easting = 0.0, northing = 0.0;
};

// PROJ's projection of a WGS84 position into `epsg` (gdaltransform).
inline std::optional<GridPoint> proj_utm(double lon, double lat, int epsg,
                                         const std::filesystem::path& dir) {
  const auto in = dir / "gdaltransform.in";
  std::ofstream(in) << std::setprecision(12) << lon << " " << lat << "\n";
  const std::string cmd =
      "/usr/bin/gdaltransform -s_srs EPSG:4326 -t_srs EPSG:" + std::to_string(epsg) +
      " -output_xy < " + in.string();
  auto out = run_tool({"/bin/sh", "-c", cmd}, dir / "gdaltransform.out");
  if (!out) return std::nullopt;
  GridPoint p;
  std::istringstream(*out) >> p.easting >> p.northing;
  return p;
}

// Every band's value at each grid position (gdallocationinfo -valonly -geoloc, the positions on
// its standard input): per position, the bands in order, or nothing outside the raster.
inline std::vector<std::vector<double>> raster_values(const std::filesystem::path& tif,
                                                      const std::vector<GridPoint>& points,
                                                      std::size_t bands,
                                                      const std::filesystem::path& dir) {
  const auto in = dir / "gdallocationinfo.in";
  {
    std::ofstream f(in);
    for (const GridPoint& p : points)
      f << fmt_double(p.easting) << " " << fmt_double(p.northing) << "\n";
  }
  auto out =
      run_tool({"/bin/sh", "-c",
                "/usr/bin/gdallocationinfo -valonly -geoloc " + tif.string() + " < " + in.string()},
               dir / "gdallocationinfo.out");
  std::vector<double> flat;
  if (out) {
    std::istringstream lines(*out);
    for (std::string line; std::getline(lines, line);) {
      if (!line.empty()) flat.push_back(std::stod(line));
    }
  }
  std::vector<std::vector<double>> v;
  if (flat.size() != points.size() * bands) return v;  // a position outside: the caller sees none
  for (std::size_t i = 0; i < points.size(); ++i) {
    v.emplace_back(flat.begin() + static_cast<std::ptrdiff_t>(i * bands),
                   flat.begin() + static_cast<std::ptrdiff_t>((i + 1) * bands));
  }
  return v;
}
inline std::vector<double> raster_values(const std::filesystem::path& tif, GridPoint p,
                                         std::size_t bands, const std::filesystem::path& dir) {
  auto v = raster_values(tif, std::vector<GridPoint>{p}, bands, dir);
  return v.empty() ? std::vector<double>{} : v.front();
}
// The 3 × 3 grid positions one pixel apart around p.
inline std::vector<GridPoint> neighbourhood(GridPoint p, double pixel) {
  std::vector<GridPoint> out;
  for (int di = -1; di <= 1; ++di) {
    for (int dj = -1; dj <= 1; ++dj)
      out.push_back({p.easting + di * pixel, p.northing + dj * pixel});
  }
  return out;
}

// The global shift the PLY's header names (comment global_shift X Y Z).
inline std::optional<std::array<double, 3>> ply_global_shift(const std::filesystem::path& ply) {
  std::ifstream in(ply, std::ios::binary);
  for (std::string line; std::getline(in, line) && line != "end_header";) {
    if (line.rfind("comment global_shift ", 0) == 0) {
      std::array<double, 3> s{};
      std::istringstream(line.substr(21)) >> s[0] >> s[1] >> s[2];
      return s;
    }
  }
  return std::nullopt;
}

// CloudCompare, headless: loads the PLY with its global shift and saves the cloud as ASCII,
// which it writes in global coordinates. The points, easting northing height.
inline std::vector<std::array<double, 3>> cloudcompare_points(const std::filesystem::path& ply,
                                                              const std::array<double, 3>& shift,
                                                              const std::filesystem::path& dir) {
  const auto asc = dir / "cloudcompare.asc";
  auto out =
      run_tool({kCloudCompare, "-SILENT", "-AUTO_SAVE", "OFF", "-O", "-GLOBAL_SHIFT",
                fmt_double(shift[0]), fmt_double(shift[1]), fmt_double(shift[2]), ply.string(),
                "-C_EXPORT_FMT", "ASC", "-PREC", "4", "-SAVE_CLOUDS", "FILE", asc.string()},
               dir / "cloudcompare.out", {"QT_QPA_PLATFORM=offscreen", "HOME=" + dir.string()});
  std::vector<std::array<double, 3>> pts;
  if (!out) return pts;
  std::ifstream in(asc);
  for (std::string line; std::getline(in, line);) {
    std::array<double, 3> p{};
    if (std::istringstream(line) >> p[0] >> p[1] >> p[2]) pts.push_back(p);
  }
  return pts;
}

// ogrinfo's feature count of a vector file's first layer, within a box (-spat) if given.
inline std::optional<int> ogr_feature_count(const std::filesystem::path& file,
                                            const std::optional<std::array<double, 4>>& box,
                                            const std::filesystem::path& dir) {
  std::vector<std::string> argv = {"/usr/bin/ogrinfo", "-ro", "-al", "-so"};
  if (box) {
    argv.push_back("-spat");
    for (double v : *box) argv.push_back(fmt_double(v));
  }
  argv.push_back(file.string());
  auto out = run_tool(argv, dir / "ogrinfo.out");
  if (!out) return std::nullopt;
  const auto at = out->find("Feature Count: ");
  if (at == std::string::npos) return std::nullopt;
  return std::stoi(out->substr(at + 15));
}

}  // namespace cavemap::test::georef
