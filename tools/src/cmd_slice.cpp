// cavemap slice: one plane of the map, from a live daemon (the daemon slices its latest
// snapshot) or from a map file, as a PNG, a CSV table, or terminal art for a look over SSH.

#include <cstdio>
#include <fstream>
#include <memory>

#include <fmt/format.h>

#include "cavemap/mapping/map_file.hpp"
#include "map_source.hpp"
#include "slice_output.hpp"
#include "subcommands.hpp"

namespace cavemap::tools {
namespace {

struct SliceOptions {
  MapSourceOptions source;
  std::string axis = "z";
  double at = 0;
  std::vector<double> bounds;
  int factor = 1;
  std::string reduce = "max";
  std::string format;  // png, csv, text; default from the output's extension
  std::filesystem::path output;
  std::filesystem::path track;
  int columns = 100;
};

std::string format_of(const SliceOptions& o) {
  if (!o.format.empty()) return o.format;
  const std::string ext = o.output.extension().string();
  if (ext == ".png") return "png";
  if (ext == ".csv") return "csv";
  if (o.output.empty()) return "text";
  throw CommandError(fmt::format("cannot tell the format of {}: use .png or .csv, or --format",
                                 o.output.string()));
}

int run_slice(const SliceOptions& o) {
  const std::string format = format_of(o);
  if (format == "png" && o.output.empty()) throw CommandError("a PNG needs an output file (-o)");
  const auto axis = mapping::parse_slice_axis(o.axis);
  if (!axis) throw CommandError(fmt::format("axis \"{}\" is not x, y or z", o.axis));
  const auto reduce = mapping::parse_slice_reduce(o.reduce);
  if (!reduce) throw CommandError(fmt::format("reduce \"{}\" is not max or mean", o.reduce));
  if (!o.bounds.empty() && o.bounds.size() != 4) {
    throw CommandError("--bounds wants four numbers: u_min,v_min,u_max,v_max (metres)");
  }

  SliceView view;
  if (!o.source.file.empty()) {
    auto map = mapping::load_map<mapping::kDefaultBrickLog2>(o.source.file);
    if (!map) throw CommandError(map.error());
    const mapping::MapSnapshot snap = map->snapshot();
    mapping::SliceRequest req;
    req.axis = *axis;
    req.position_m = o.at;
    req.factor = o.factor;
    req.reduce = *reduce;
    if (!o.bounds.empty())
      req.bounds = std::array<double, 4>{o.bounds[0], o.bounds[1], o.bounds[2], o.bounds[3]};
    req.clip_to_known = true;  // as the daemon's slice does: the same picture either way
    auto slice = mapping::extract_slice(snap, req);
    if (!slice) throw CommandError(slice.error());
    view.slice = std::move(*slice);
    view.scale = snap.scale();
  } else {
    ApiClient client(o.source.endpoint);
    client.set_timeout(std::chrono::seconds(30));
    nlohmann::json req = {{"cmd", "slice"},
                          {"axis", o.axis},
                          {"position", o.at},
                          {"factor", o.factor},
                          {"reduce", o.reduce}};
    if (!o.bounds.empty()) req["bounds"] = o.bounds;
    const nlohmann::json reply = client.request(req, "SLICE");
    view.slice = slice_from_json(reply);
    view.scale = map_params_from_json(reply.at("params")).scale;
  }
  view.title = fmt::format("{} = {:.2f} m, {:.2f} m pixels, map version {}", o.axis, o.at,
                           view.slice.pixel_m, view.slice.map_version);
  if (!o.track.empty()) {
    auto track = read_track_csv(o.track);
    if (!track) throw CommandError(track.error());
    view.track = std::move(*track);
  }

  if (format == "png") {
    const RgbImage img = render_slice(view);
    auto w = write_png(
        img, o.output,
        {{"Title", view.title},
         {"Software", "cavemap slice"},
         {"Comment", fmt::format("origin {} {} m, pixel {} m, {} x {} pixels", view.slice.origin_u,
                                 view.slice.origin_v, view.slice.pixel_m, view.slice.width,
                                 view.slice.height)}});
    if (!w) throw CommandError(w.error());
    return 0;
  }
  const std::string text = format == "csv"    ? slice_csv(view)
                           : format == "text" ? slice_art(view, o.columns)
                                              : "";
  if (text.empty())
    throw CommandError(fmt::format("format \"{}\" is not png, csv or text", format));
  if (o.output.empty()) {
    std::fwrite(text.data(), 1, text.size(), stdout);
    return 0;
  }
  std::ofstream out(o.output, std::ios::binary);
  out << text;
  if (!out.flush()) throw CommandError(fmt::format("cannot write {}", o.output.string()));
  return 0;
}

}  // namespace

void add_slice(CLI::App& app, Action& action) {
  auto* cmd = app.add_subcommand("slice", "one map slice as PNG, CSV or terminal art");
  auto o = std::make_shared<SliceOptions>();
  add_map_source_options(*cmd, o->source);
  cmd->add_option("--axis", o->axis, "the axis across the slice: x, y or z")->capture_default_str();
  cmd->add_option("--at", o->at, "the slice's position along the axis, metres")
      ->capture_default_str();
  cmd->add_option("--bounds", o->bounds, "u_min,v_min,u_max,v_max in metres (default: the map)")
      ->delimiter(',')
      ->expected(4);
  cmd->add_option("--factor", o->factor, "output pixel = factor × factor cells")
      ->capture_default_str()
      ->check(CLI::Range(1, 1024));
  cmd->add_option("--reduce", o->reduce, "max or mean over a pixel's cells")->capture_default_str();
  cmd->add_option("--format", o->format, "png, csv or text (default: from the output name)");
  cmd->add_option("-o,--output", o->output, "output file (default: terminal art on stdout)");
  cmd->add_option("--track", o->track, "draw the ROV track from a CSV of x,y,z (metres)")
      ->check(CLI::ExistingFile);
  cmd->add_option("--columns", o->columns, "terminal art width")
      ->capture_default_str()
      ->check(CLI::Range(10, 1000));
  cmd->callback([&action, o] { action = [o] { return run_slice(*o); }; });
}

}  // namespace cavemap::tools
