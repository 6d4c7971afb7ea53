// cavemap track LOG... -o OUT: the ROV's track from acquisition logs, as GeoJSON or KML for GIS
// and Google Earth, or as the x,y,z CSV `cavemap slice --track` draws (docs/georeferencing.md).

#include <cstdio>
#include <ctime>
#include <fstream>
#include <memory>

#include <fmt/format.h>

#include "cavemap/protocol/acqlog/channel_layout.hpp"
#include "geo/georef_options.hpp"
#include "geo/vector_file.hpp"
#include "subcommands.hpp"
#include "track_log.hpp"

namespace cavemap::tools {
namespace {

struct TrackOptions {
  std::vector<std::filesystem::path> logs;
  std::filesystem::path output;
  std::string topic = std::string(protocol::acqlog::kPoseTopic);
  std::string format;  // geojson, kml, csv; default from the name
  geo::CrsOptions crs;
  double max_gap_s = 30.0;
};

std::string format_of(const TrackOptions& o) {
  if (!o.format.empty()) return o.format;
  const std::string ext = o.output.extension().string();
  if (ext == ".geojson" || ext == ".json") return "geojson";
  if (ext == ".kml") return "kml";
  if (ext == ".csv") return "csv";
  throw CommandError(fmt::format(
      "cannot tell the format of {}: use .geojson, .kml or .csv, or --format", o.output.string()));
}

std::string iso_utc(std::int64_t ns) {
  const std::time_t s = static_cast<std::time_t>(ns / 1'000'000'000);
  std::tm tm{};
  gmtime_r(&s, &tm);
  return fmt::format("{:04}-{:02}-{:02}T{:02}:{:02}:{:02}.{:03}Z", tm.tm_year + 1900, tm.tm_mon + 1,
                     tm.tm_mday, tm.tm_hour, tm.tm_min, tm.tm_sec, (ns / 1'000'000) % 1000);
}

int write_csv(const Track& track, const TrackOptions& o) {
  std::ofstream out(o.output);
  out << fmt::format("# cavemap track: {} points of {}; x east, y north, z up (m, local frame)\n",
                     track.points.size(), track.topic);
  for (const TrackPoint& p : track.points) {
    out << fmt::format("{:.3f},{:.3f},{:.3f}\n", p.local.x, p.local.y, p.local.z);
  }
  if (!out.flush()) throw CommandError(fmt::format("cannot write {}", o.output.string()));
  return 0;
}

int run_track(const TrackOptions& o) {
  const std::string format = format_of(o);
  if (format != "geojson" && format != "kml" && format != "csv") {
    throw CommandError(fmt::format("format \"{}\" is not geojson, kml or csv", format));
  }
  auto track = read_track(o.logs, o.topic);
  if (!track) throw CommandError(track.error());
  if (track->points.empty()) throw CommandError(fmt::format("{} holds no positions", o.topic));
  if (track->bad_messages > 0) {
    std::fprintf(stderr, "warning: %llu messages on %s did not decode and were left out\n",
                 static_cast<unsigned long long>(track->bad_messages), o.topic.c_str());
  }
  if (format == "csv") return write_csv(*track, o);

  const std::string crs = geo::chosen_crs(o.crs, "wgs84");
  if (crs != "wgs84" && crs != "utm") throw CommandError("--crs is wgs84 or utm for a track");
  if (format == "kml" && crs != "wgs84") throw CommandError("KML is WGS84 only: leave out --crs");
  const mapping::geo::ProjectedFrame frame = geo::projected_frame(o.crs, track->anchor);
  const bool wgs84 = crs == "wgs84";
  const geo::VectorCoordinates coordinates = format == "kml" ? geo::VectorCoordinates::kml_wgs84
                                             : wgs84         ? geo::VectorCoordinates::geojson_wgs84
                                                             : geo::VectorCoordinates::projected;

  // One line per stretch without a gap longer than max_gap_s (a daemon restart, the sonar off).
  auto lines = std::make_unique<OGRMultiLineString>();
  auto line = std::make_unique<OGRLineString>();
  std::int64_t last = track->points.front().utc_ns;
  for (const TrackPoint& p : track->points) {
    if (static_cast<double>(p.utc_ns - last) * 1e-9 > o.max_gap_s && line->getNumPoints() > 0) {
      lines->addGeometryDirectly(line.release());
      line = std::make_unique<OGRLineString>();
    }
    last = p.utc_ns;
    const auto g = geo::vector_point(frame, p.local, coordinates);
    if (!g)
      throw CommandError(fmt::format("a track point cannot be projected in {}", frame.name()));
    line->addPoint(g->x, g->y, g->z);
  }
  lines->addGeometryDirectly(line.release());
  std::vector<geo::Feature> features(1);
  features[0].geometry = std::move(lines);
  const auto& pts = track->points;
  features[0].text = {{"name", fmt::format("ROV track ({})", o.topic)},
                      {"topic", o.topic},
                      {"start_utc", iso_utc(pts.front().utc_ns)},
                      {"end_utc", iso_utc(pts.back().utc_ns)}};
  features[0].numbers = {
      {"points", static_cast<double>(pts.size())},
      {"duration_s", static_cast<double>(pts.back().utc_ns - pts.front().utc_ns) * 1e-9}};
  auto w = geo::write_vector(o.output,
                             format == "kml" ? geo::VectorFormat::kml : geo::VectorFormat::geojson,
                             wgs84 ? geo::kWgs84Epsg : frame.epsg(), "track", features);
  if (!w) throw CommandError(w.error());
  std::fprintf(stderr, "%s: %zu points of %s in %s\n", o.output.c_str(), pts.size(),
               o.topic.c_str(), wgs84 ? "WGS84" : frame.name().c_str());
  return 0;
}

}  // namespace

void add_track(CLI::App& app, Action& action) {
  auto* cmd =
      app.add_subcommand("track", "the ROV's track from acquisition logs as GeoJSON, KML or CSV");
  auto o = std::make_shared<TrackOptions>();
  cmd->add_option("logs", o->logs, "acquisition logs (.mcap), in order")
      ->required()
      ->check(CLI::ExistingFile);
  cmd->add_option("-o,--output", o->output, "output file (.geojson, .kml, .csv)")->required();
  cmd->add_option("--topic", o->topic, "the log topic holding the positions")
      ->capture_default_str();
  cmd->add_option("--format", o->format, "geojson, kml or csv (default: from the name)");
  geo::add_crs_options(*cmd, o->crs, "wgs84 or utm", "wgs84");
  cmd->add_option("--max-gap", o->max_gap_s, "start a new line after a gap this long (s)")
      ->capture_default_str()
      ->check(CLI::Range(0.1, 86400.0));
  cmd->callback([&action, o] { action = [o] { return run_track(*o); }; });
}

}  // namespace cavemap::tools
