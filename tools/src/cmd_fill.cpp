// cavemap fill MAP -o OUT: wall filling on a map file (docs/fill.md), every parameter a flag.
//
// OUT receives the fill layer only (the filled cells; the measured map is never changed), a map
// file like any other; --merged FILE also writes measured and filled cells in one map (measured
// evidence wins). A refill starts from MAP again.

#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "cavemap/mapping/fill_config.hpp"
#include "cavemap/mapping/map_file.hpp"
#include "cavemap/mapping/wall_fill.hpp"
#include "subcommands.hpp"

namespace cavemap::tools {
namespace {

struct FillOptions {
  std::string map;
  std::string output;
  std::string merged;
  std::string axis = "z";
  std::string interpolation = "linear";
  std::string direction = "cells";
  std::string track;
  bool json = false;
  mapping::FillParams params;
};

mapping::Vec3 parse_vector(const std::string& text) {
  mapping::Vec3 v;
  char c1 = 0, c2 = 0;
  std::istringstream in(text);
  if (!(in >> v.x >> c1 >> v.y >> c2 >> v.z) || c1 != ',' || c2 != ',' || !in.eof()) {
    throw CommandError(
        fmt::format("--direction \"{}\": expected cells, track or X,Y,Z (e.g. 0,1,0)", text));
  }
  return v;
}

// The ROV's track: one "x,y,z" (metres, the map's frame) per line; '#' starts a comment.
std::vector<mapping::Vec3> read_track(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw CommandError(fmt::format("{}: cannot open the track", path));
  std::vector<mapping::Vec3> track;
  std::string line;
  for (int n = 1; std::getline(in, line); ++n) {
    if (const auto hash = line.find('#'); hash != std::string::npos) line.resize(hash);
    if (line.find_first_not_of(" \t\r") == std::string::npos) continue;
    mapping::Vec3 p;
    char c1 = 0, c2 = 0;
    std::istringstream l(line);
    if (!(l >> p.x >> c1 >> p.y >> c2 >> p.z) || c1 != ',' || c2 != ',' ||
        !std::isfinite(p.x + p.y + p.z)) {
      throw CommandError(fmt::format("{}:{}: expected x,y,z in metres", path, n));
    }
    l >> std::ws;
    if (!l.eof()) throw CommandError(fmt::format("{}:{}: trailing text after x,y,z", path, n));
    track.push_back(p);
  }
  if (track.size() < 2) {
    throw CommandError(fmt::format("{}: a track needs at least two points", path));
  }
  return track;
}

bool same_file(const std::string& a, const std::string& b) {
  std::error_code ec;
  return std::filesystem::equivalent(a, b, ec) && !ec;
}

int run_fill(FillOptions o) {
  mapping::FillParams& p = o.params;
  p.axis = o.axis == "x"   ? mapping::FillAxis::x
           : o.axis == "y" ? mapping::FillAxis::y
                           : mapping::FillAxis::z;
  p.interpolation = o.interpolation == "confidence" ? mapping::FillInterpolation::confidence
                                                    : mapping::FillInterpolation::linear;
  std::vector<mapping::Vec3> track;
  if (o.direction == "cells") {
    p.direction_source = mapping::DirectionSource::cells;
  } else if (o.direction == "track") {
    p.direction_source = mapping::DirectionSource::track;
    if (o.track.empty()) throw CommandError("--direction track needs --track FILE");
  } else {
    p.direction_source = mapping::DirectionSource::given;
    p.direction = parse_vector(o.direction);
  }
  if (!o.track.empty()) track = read_track(o.track);
  if (const std::string why = mapping::validate(p); !why.empty()) throw CommandError(why);
  // The fill layer must never replace the measured map it came from.
  if (same_file(o.map, o.output) || (!o.merged.empty() && same_file(o.map, o.merged))) {
    throw CommandError(fmt::format("{}: the output would overwrite the measured map", o.map));
  }
  if (!o.merged.empty() && o.merged == o.output) {
    throw CommandError("--merged and --output must be different files");
  }

  auto loaded = mapping::load_map<mapping::kDefaultBrickLog2>(o.map);
  if (!loaded) throw CommandError(loaded.error());
  const mapping::MapSnapshot measured = loaded->snapshot();

  mapping::FillOptions fo;
  fo.track = track;
  const bool tty = isatty(STDERR_FILENO) == 1 && !o.json;
  if (tty) {
    fo.progress = [](double f) {
      const int width = 40, done = static_cast<int>(f * width);
      std::fprintf(stderr, "\rfilling [%.*s%*s] %3.0f%%", done,
                   "========================================", width - done, "", f * 100);
      std::fflush(stderr);
    };
  }
  mapping::FillResult r = mapping::fill_walls(measured, p, fo);
  if (tty) std::fputc('\n', stderr);
  const mapping::MapSnapshot fill = r.fill.snapshot();
  if (auto saved = mapping::save_map(fill, o.output); !saved) throw CommandError(saved.error());
  if (!o.merged.empty()) {
    mapping::OctreeMap merged = mapping::merge_fill(measured, fill);
    if (auto saved = mapping::save_map(merged.snapshot(), o.merged); !saved) {
      throw CommandError(saved.error());
    }
  }

  const mapping::FillStats& s = r.stats;
  if (o.json) {
    nlohmann::json j = mapping::to_json(s);
    j["type"] = "fill";
    j["output"] = o.output;
    j["merged"] = o.merged.empty() ? nlohmann::json() : nlohmann::json(o.merged);
    std::printf("%s\n", j.dump().c_str());
  } else {
    std::printf(
        "filled %llu cells in %.2f s: %llu layers, %llu wall cells, %llu clusters, %llu pairs "
        "(rejected: %llu by angle, %llu taken, %llu without direction); %llu measured cells "
        "kept\nwrote %s%s\n",
        static_cast<unsigned long long>(s.cells_filled), s.seconds,
        static_cast<unsigned long long>(s.layers), static_cast<unsigned long long>(s.wall_cells),
        static_cast<unsigned long long>(s.clusters), static_cast<unsigned long long>(s.pairs),
        static_cast<unsigned long long>(s.rejected_angle),
        static_cast<unsigned long long>(s.rejected_taken),
        static_cast<unsigned long long>(s.no_direction),
        static_cast<unsigned long long>(s.cells_measured_kept), o.output.c_str(),
        o.merged.empty() ? "" : (" and " + o.merged).c_str());
  }
  return 0;
}

}  // namespace

void add_fill(CLI::App& app, Action& action) {
  auto o = std::make_shared<FillOptions>();
  const mapping::FillParams d;
  CLI::App* cmd = app.add_subcommand(
      "fill", "Wall filling: grow walls between the sonar's slices (docs/fill.md)");
  cmd->add_option("MAP", o->map, "the measured map (.cvm)")->required();
  cmd->add_option("-o,--output", o->output, "the fill layer: only the filled cells (.cvm)")
      ->required();
  cmd->add_option("--merged", o->merged, "also write measured and filled cells in one map");
  cmd->add_option("--axis", o->axis, "layers across this axis (z: horizontal layers)")
      ->check(CLI::IsMember({"x", "y", "z"}))
      ->capture_default_str();
  cmd->add_option("--threshold", o->params.threshold, "cells at or above this probability are wall")
      ->default_val(d.threshold);
  cmd->add_option("--cluster-radius", o->params.cluster_radius_m,
                  "neighbours within this distance join a cluster, m (1.5 cells: 8-connected)")
      ->default_val(d.cluster_radius_m);
  cmd->add_option("--cutoff-angle", o->params.cutoff_angle_deg,
                  "pairs more than this off the tunnel direction are rejected, degrees")
      ->default_val(d.cutoff_angle_deg);
  cmd->add_option("--max-gap", o->params.max_gap_m, "clusters further apart are not joined, m")
      ->default_val(d.max_gap_m);
  cmd->add_option("--min-cluster-cells", o->params.min_cluster_cells,
                  "smaller clusters are ignored")
      ->default_val(d.min_cluster_cells);
  cmd->add_option("--interpolation", o->interpolation, "linear, or confidence (weaker mid-gap)")
      ->check(CLI::IsMember({"linear", "confidence"}))
      ->capture_default_str();
  cmd->add_option("--confidence-length", o->params.confidence_length_m,
                  "confidence: evidence fades as exp(-distance / this), m")
      ->default_val(d.confidence_length_m);
  cmd->add_option("--direction", o->direction,
                  "the tunnel direction V*: cells (estimated from the walls), track (from "
                  "--track), or X,Y,Z")
      ->capture_default_str();
  cmd->add_option("--track", o->track, "the ROV's track: x,y,z per line (m, the map's frame)");
  cmd->add_option("--segment-length", o->params.segment_length_m,
                  "window of the estimated direction, m (at least twice the tunnel's width)")
      ->default_val(d.segment_length_m);
  cmd->add_flag("--json", o->json, "print the figures as one JSON object");
  cmd->callback([o, &action] { action = [o] { return run_fill(*o); }; });
}

}  // namespace cavemap::tools
