// cavemap export: a map (live from the daemon, or a map file) as PLY, OctoMap .bt / .ot, XYZ or
// a stack of PNG slices, with a progress bar on a terminal.

#include <cstdio>
#include <fstream>
#include <memory>

#include <fmt/format.h>

#include "cavemap/mapping/map_export.hpp"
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
  int step = 1;    // png-stack: every step-th cell layer
  int factor = 1;  // png-stack: pixel = factor × factor cells
};

std::string format_of(const ExportOptions& o) {
  if (!o.format.empty()) return o.format;
  const std::string ext = o.output.extension().string();
  if (ext == ".ply") return "ply";
  if (ext == ".bt") return "bt";
  if (ext == ".ot") return "ot";
  if (ext == ".xyz") return "xyz";
  if (ext.empty()) return "png-stack";
  throw CommandError(fmt::format(
      "cannot tell the format of {}: use .ply, .bt, .ot, .xyz, a directory, or --format",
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
  if (format != "ply" && format != "bt" && format != "ot" && format != "xyz" &&
      format != "png-stack") {
    throw CommandError(fmt::format("format \"{}\" is not ply, bt, ot, xyz or png-stack", format));
  }
  const mapping::MapSnapshot map = load_map_source(o.source);
  if (format == "png-stack") return export_stack(map, o);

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
    r = mapping::write_ply(map, out, {o.threshold}, on_progress);
  } else if (format == "xyz") {
    r = mapping::write_xyz(map, out, {o.threshold}, on_progress);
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
  auto* cmd =
      app.add_subcommand("export", "a map as PLY, OctoMap .bt/.ot, XYZ or a PNG slice stack");
  auto o = std::make_shared<ExportOptions>();
  add_map_source_options(*cmd, o->source);
  cmd->add_option("-o,--output", o->output, "output file, or a directory for png-stack")
      ->required();
  cmd->add_option("--format", o->format, "ply, bt, ot, xyz or png-stack (default: from the name)");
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
  cmd->callback([&action, o] { action = [o] { return run_export(*o); }; });
}

}  // namespace cavemap::tools
