// cavemap export: a map (live from the daemon, or a map file) as PLY, OctoMap .bt / .ot, XYZ or
// a stack of PNG slices, with a progress bar on a terminal; and georeferenced for GIS
// (docs/georeferencing.md): PLY and XYZ in UTM with a .prj, a GeoTIFF plan view or slice, the
// cave's outline at a depth as GeoJSON or KML.

#include <cstdio>
#include <fstream>
#include <memory>
#include <optional>

#include <fmt/format.h>

#include "cavemap/mapping/map_export.hpp"
#include "geo/gdal_support.hpp"
#include "geo/georef_export.hpp"
#include "geo/georef_options.hpp"
#include "map_source.hpp"
#include "progress.hpp"
#include "slice_output.hpp"
#include "subcommands.hpp"

namespace cavemap::tools {
namespace {

struct ExportOptions {
  MapSourceOptions source;
  std::filesystem::path output;
  std::string format;  // ply, bt, ot, xyz, png-stack; default from the output name
  double threshold = 0.5;
  std::string axis = "z";
  int step = 1;                   // png-stack: every step-th cell layer
  int factor = 1;                 // png-stack: pixel = factor × factor cells
  geo::CrsOptions crs;            // ply, xyz: local (default) or utm; outline: wgs84 or utm
  std::optional<double> depth_m;  // slice-tiff, outline: the depth (m, positive down)
  std::optional<double> pixel_m;  // GeoTIFF pixel (default: the map's cell)
};

std::string format_of(const ExportOptions& o) {
  if (!o.format.empty()) return o.format;
  const std::string ext = o.output.extension().string();
  if (ext == ".ply") return "ply";
  if (ext == ".bt") return "bt";
  if (ext == ".ot") return "ot";
  if (ext == ".xyz") return "xyz";
  if (ext == ".tif" || ext == ".tiff") return o.depth_m ? "slice-tiff" : "plan-tiff";
  if (ext == ".geojson" || ext == ".json") return "outline-geojson";
  if (ext == ".kml") return "outline-kml";
  if (ext.empty()) return "png-stack";
  throw CommandError(
      fmt::format("cannot tell the format of {}: use .ply, .bt, .ot, .xyz, .tif, .geojson, .kml, a "
                  "directory, or --format",
                  o.output.string()));
}

int export_stack(const mapping::MapSnapshot& map, const ExportOptions& o) {
  const auto axis = mapping::parse_slice_axis(o.axis);
  if (!axis) throw CommandError(fmt::format("axis \"{}\" is not x, y or z", o.axis));
  const auto box = mapping::known_cell_box(map);
  if (!box) throw CommandError("the map has no known cells");
  std::error_code ec;
  std::filesystem::create_directories(o.output, ec);
  if (ec) throw CommandError(fmt::format("cannot create {}: {}", o.output.string(), ec.message()));
  const auto axes = mapping::plane_axes(*axis);
  const auto comp = [](const mapping::CellKey& k, int a) {
    return a == 0 ? k.x : a == 1 ? k.y : k.z;
  };
  const double res = map.resolution();
  // Every image covers the same extent, so the stack lines up frame by frame.
  const std::array<double, 4> bounds = {comp(box->lo, axes[0]) * res, comp(box->lo, axes[1]) * res,
                                        (comp(box->hi, axes[0]) + 1) * res,
                                        (comp(box->hi, axes[1]) + 1) * res};
  const std::int32_t lo = comp(box->lo, axes[2]), hi = comp(box->hi, axes[2]);
  const auto total = static_cast<std::uint64_t>((hi - lo) / o.step + 1);
  Progress progress("writing slices");
  std::uint64_t n = 0;
  for (std::int64_t layer = lo; layer <= hi; layer += o.step, ++n) {
    mapping::SliceRequest req;
    req.axis = *axis;
    req.position_m = (static_cast<double>(layer) + 0.5) * res;
    req.bounds = bounds;
    req.factor = o.factor;
    auto slice = mapping::extract_slice(map, req, box);
    if (!slice) throw CommandError(slice.error());
    SliceView view{
        std::move(*slice),
        map.scale(),
        fmt::format("{} = {:.2f} m, map version {}", o.axis, req.position_m, map.version()),
        {}};
    const auto name = o.output / fmt::format("slice_{}_{:04}.png", o.axis, n);
    if (auto w = write_png(render_slice(view), name, {{"Title", view.title}}); !w) {
      throw CommandError(w.error());
    }
    progress.update(n + 1, total);
  }
  progress.finish();
  std::fprintf(stderr, "%llu slices in %s\n", static_cast<unsigned long long>(n), o.output.c_str());
  return 0;
}

int run_export(const ExportOptions& o) {
  const std::string format = format_of(o);
  const bool georef = format == "plan-tiff" || format == "slice-tiff" ||
                      format == "outline-geojson" || format == "outline-kml";
  if (format != "ply" && format != "bt" && format != "ot" && format != "xyz" &&
      format != "png-stack" && !georef) {
    throw CommandError(
        fmt::format("format \"{}\" is not ply, bt, ot, xyz, png-stack, plan-tiff, slice-tiff, "
                    "outline-geojson or outline-kml",
                    format));
  }
  // Options that do not apply are errors before any work, not silently ignored.
  const std::string crs = geo::chosen_crs(o.crs, georef ? "utm" : "local");
  if (!georef && crs != "local" && !(crs == "utm" && (format == "ply" || format == "xyz"))) {
    throw CommandError(crs == "utm" ? "--crs utm is for PLY and XYZ (OctoMap files and PNG "
                                      "stacks are in the local frame)"
                                    : "--crs is local or utm for PLY and XYZ");
  }
  if (!georef && (o.depth_m || o.pixel_m)) {
    throw CommandError("--depth and --pixel are for the GeoTIFF and outline formats");
  }
  const mapping::MapSnapshot map = load_map_source(o.source);
  if (format == "png-stack") return export_stack(map, o);
  if (georef) {
    geo::GeorefExport g;
    g.output = o.output;
    g.format = format;
    g.crs = o.crs;
    g.threshold = o.threshold;
    g.depth_m = o.depth_m;
    g.pixel_m = o.pixel_m;
    return geo::run_georef_export(map, g);
  }
  std::optional<mapping::geo::ProjectedFrame> frame;
  if (crs == "utm") frame.emplace(geo::projected_frame(o.crs, map.params().anchor));
  const mapping::PointExportOptions points{o.threshold, frame ? &*frame : nullptr};

  // A temporary beside the output, renamed when complete: a cancelled export leaves no torn file.
  const std::filesystem::path tmp = o.output.string() + ".partial";
  std::ofstream out(tmp, std::ios::binary);
  if (!out) throw CommandError(fmt::format("cannot write {}", o.output.string()));
  Progress progress(fmt::format("writing {}", o.output.filename().string()));
  const auto on_progress = [&](std::uint64_t done, std::uint64_t total) {
    progress.update(done, total);
  };
  tl::expected<mapping::ExportResult, std::string> r;
  if (format == "ply") {
    r = mapping::write_ply(map, out, points, on_progress);
  } else if (format == "xyz") {
    r = mapping::write_xyz(map, out, points, on_progress);
  } else {
    r = mapping::write_octomap(
        map, out,
        format == "bt" ? mapping::OctomapFormat::binary_bt : mapping::OctomapFormat::full_ot,
        on_progress);
  }
  progress.finish();
  out.close();
  if (!r || !out) {
    std::error_code ec;
    std::filesystem::remove(tmp, ec);
    throw CommandError(fmt::format("{}: {}", o.output.string(), r ? "write failed" : r.error()));
  }
  std::error_code ec;
  std::filesystem::rename(tmp, o.output, ec);
  if (ec) throw CommandError(fmt::format("cannot write {}: {}", o.output.string(), ec.message()));
  std::fprintf(stderr, "%s: %llu cells, %llu bytes\n", o.output.c_str(),
               static_cast<unsigned long long>(r->cells),
               static_cast<unsigned long long>(r->bytes));
  if (frame) {
    // The CRS beside the points, as GIS software looks for it: map.ply -> map.prj.
    const auto prj = std::filesystem::path(o.output).replace_extension(".prj");
    if (auto w = geo::write_prj(prj, frame->epsg()); !w) throw CommandError(w.error());
    const mapping::Vec3 shift = frame->global_shift();
    std::fprintf(stderr, "%s: EPSG:%d %s; CloudCompare global shift %.0f %.0f %.0f\n", prj.c_str(),
                 frame->epsg(), frame->name().c_str(), shift.x, shift.y, shift.z);
  }
  if (r->outside_octomap > 0) {
    std::fprintf(
        stderr,
        "warning: %llu known cells lie outside OctoMap's +-32768-cell cube and were left out\n",
        static_cast<unsigned long long>(r->outside_octomap));
  }
  return 0;
}

}  // namespace

void add_export(CLI::App& app, Action& action) {
  auto* cmd = app.add_subcommand(
      "export",
      "a map as PLY, OctoMap .bt/.ot, XYZ, a PNG slice stack, a GeoTIFF plan view or slice, or "
      "the outline at a depth as GeoJSON/KML");
  auto o = std::make_shared<ExportOptions>();
  add_map_source_options(*cmd, o->source);
  cmd->add_option("-o,--output", o->output, "output file, or a directory for png-stack")
      ->required();
  cmd->add_option("--format", o->format,
                  "ply, bt, ot, xyz, png-stack, plan-tiff, slice-tiff, outline-geojson or "
                  "outline-kml (default: from the name; .tif with --depth is slice-tiff)");
  cmd->add_option("--threshold", o->threshold, "PLY/XYZ: occupied when p is above this")
      ->capture_default_str()
      ->check(CLI::Range(0.0, 1.0));
  cmd->add_option("--axis", o->axis, "png-stack: the axis across the slices")
      ->capture_default_str();
  cmd->add_option("--step", o->step, "png-stack: every N-th cell layer")
      ->capture_default_str()
      ->check(CLI::Range(1, 100000));
  cmd->add_option("--factor", o->factor, "png-stack: pixel = factor × factor cells")
      ->capture_default_str()
      ->check(CLI::Range(1, 1024));
  geo::add_crs_options(*cmd, o->crs, "local or utm (PLY, XYZ); wgs84 or utm (GeoJSON)",
                       "local; GeoJSON wgs84");
  cmd->add_option("--depth", o->depth_m,
                  "slice-tiff, outline: the depth, metres below the surface");
  cmd->add_option("--pixel", o->pixel_m, "GeoTIFF pixel size, metres (default: the map's cell)")
      ->check(CLI::Range(0.001, 1000.0));
  cmd->callback([&action, o] { action = [o] { return run_export(*o); }; });
}

}  // namespace cavemap::tools
