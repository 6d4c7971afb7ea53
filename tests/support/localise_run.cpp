#include "localise_run.hpp"

#include "binary_file.hpp"

#include <time.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <unordered_map>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "cavemap/mapping/head_geometry.hpp"
#include "cavemap/mapping/localise/scan_graph.hpp"
#include "cavemap/mapping/octree_node.hpp"
#include "cavemap/mapping/placed_ray_codec.hpp"
#include "cavemap/mapping/pose/pose_pipeline.hpp"
#include "cavemap/mapping/sonar_model.hpp"
#include "cavemap/protocol/common/config_reader.hpp"

namespace cavemap::test {
namespace {

namespace sw = sim::world;
using mapping::PlacedRay;

double thread_cpu_s() {
  timespec ts{};
  ::clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + static_cast<double>(ts.tv_nsec) * 1e-9;
}

nlohmann::json generated_config(const sw::SurveyFeed& feed) {
  sw::SurveyRunOptions run = feed.run();
  run.speed = 1.0;
  return sw::daemon_config(run, feed.world(), feed.survey().at(0.0).mounting);
}

// The cache: every placed ping of a run, as the codec's bytes plus the state and the truth.
constexpr std::uint32_t kCacheMagic = 0x4C4F4331;  // "LOC1"

std::filesystem::path cache_file(const std::filesystem::path& dir, const sw::SurveyFeed& feed) {
  const auto& r = feed.run();
  const auto& o = feed.options();
  return dir / fmt::format("placed-{}-{}-s{}-e{}-p{}-{}-{:.0f}-{:.0f}.bin", r.world, r.survey,
                           r.seed, r.echo_noise, r.position_noise,
                           r.tether == sw::TetherMode::relative ? "rel" : "abs", o.start_s,
                           std::min(o.end_s, 1e9));
}

void save_cache(const std::filesystem::path& file, const PlacedSurvey& s) {
  std::ofstream out(file, std::ios::binary | std::ios::trunc);
  put(out, kCacheMagic);
  put(out, static_cast<std::uint64_t>(s.pings.size()));
  put(out, s.unknown);
  put(out, s.survey_s);
  for (const PlacedPing& p : s.pings) {
    for (const PlacedRay* r : {&p.ray, &p.truth_ray}) {
      const auto bytes = mapping::encode_placed_ray(*r);
      put(out, static_cast<std::uint32_t>(bytes.size()));
      out.write(reinterpret_cast<const char*>(bytes.data()),
                static_cast<std::streamsize>(bytes.size()));
      put(out, r->water_surface_z);
    }
    put(out, p.state);
    put(out, p.truth);
    put(out, p.span);
  }
}

std::optional<PlacedSurvey> load_cache(const std::filesystem::path& file) {
  std::ifstream in(file, std::ios::binary);
  if (!in) return std::nullopt;
  std::uint32_t magic = 0;
  std::uint64_t n = 0;
  PlacedSurvey s;
  if (!get(in, magic) || magic != kCacheMagic || !get(in, n) || !get(in, s.unknown) ||
      !get(in, s.survey_s)) {
    return std::nullopt;
  }
  s.pings.resize(n);
  std::vector<std::uint8_t> bytes;
  for (PlacedPing& p : s.pings) {
    for (PlacedRay* r : {&p.ray, &p.truth_ray}) {
      std::uint32_t size = 0;
      if (!get(in, size) || size > (1u << 20)) return std::nullopt;
      bytes.resize(size);
      if (!in.read(reinterpret_cast<char*>(bytes.data()), size)) return std::nullopt;
      auto ray = mapping::decode_placed_ray(bytes);
      if (!ray) return std::nullopt;
      *r = std::move(*ray);
      if (!get(in, r->water_surface_z)) return std::nullopt;
    }
    if (!get(in, p.state) || !get(in, p.truth) || !get(in, p.span)) return std::nullopt;
  }
  return s;
}

int span_at(const std::vector<sw::MountingSpan>& spans, double t) {
  for (std::size_t i = 0; i < spans.size(); ++i) {
    if (t < spans[i].end_s) return static_cast<int>(i);
  }
  return static_cast<int>(spans.size()) - 1;
}

mapping::BodyPose pose_of(const mapping::pose::RovState& s) {
  return {s.position, s.heading_deg, s.pitch_deg, s.roll_deg};
}

}  // namespace

mapping::pose::PoseConfig survey_pose_config(const sw::SurveyFeed& feed) {
  const nlohmann::json j = generated_config(feed)["pose"];
  protocol::ConfigNode node(j, "pose");
  return mapping::pose::parse_pose_config(node);
}

mapping::MapConfig survey_map_config(const sw::SurveyFeed& feed) {
  const nlohmann::json j = generated_config(feed)["map"];
  protocol::ConfigNode node(j, "map");
  return mapping::parse_map_config(node);
}

PlacedSurvey place_survey(const sw::SurveyFeed& feed, const mapping::pose::PoseConfig& pose,
                          const std::optional<std::filesystem::path>& cache_dir) {
  if (cache_dir) {
    if (auto cached = load_cache(cache_file(*cache_dir, feed))) return std::move(*cached);
  }
  PlacedSurvey out;
  mapping::pose::PosePipeline pipeline(pose);
  const auto spans = sw::mounting_spans(feed.survey());
  std::unordered_map<std::int64_t, double> angle_of;  // ping UTC time -> head angle
  pipeline.add_ray_sink([&](const PlacedRay& ray) {
    PlacedPing p;
    p.ray = ray;
    p.state = *pipeline.last_placed_state();
    const double t = feed.survey_s(p.state.t_ns);
    const sw::SurveyState truth = feed.survey().at(t);
    p.truth = truth.rov;
    p.span = span_at(spans, t);
    const auto a = angle_of.find(ray.time_ns);
    const double angle = a != angle_of.end() ? a->second : 0.0;
    if (a != angle_of.end()) angle_of.erase(a);
    const mapping::Beam b = mapping::beam_at(feed.survey().head_at(t), angle);
    p.truth_ray = ray;
    p.truth_ray.origin = b.origin;
    p.truth_ray.direction = b.direction;
    p.truth_ray.plane_normal = b.plane_normal;
    out.pings.push_back(std::move(p));
  });
  feed.play([&](std::string_view device, const protocol::Record& record) {
    if (const auto* ping = std::get_if<protocol::SonarPing>(&record)) {
      angle_of[ping->time.utc_ns] = ping->head_angle_rad();
    }
    pipeline.ingest(device, record);
  });
  pipeline.flush();
  out.unknown = pipeline.rays().unknown_total();
  out.survey_s = feed.end_s() - feed.options().start_s;
  if (cache_dir) {
    std::error_code ec;
    std::filesystem::create_directories(*cache_dir, ec);
    save_cache(cache_file(*cache_dir, feed), out);
  }
  return out;
}

TrackError track_error(const std::vector<mapping::BodyPose>& track,
                       const std::vector<mapping::BodyPose>& truth) {
  TrackError e;
  const std::size_t n = std::min(track.size(), truth.size());
  if (n == 0) return e;
  std::vector<double> horizontal(n);
  double sh = 0, sv = 0, sa = 0;
  for (std::size_t i = 0; i < n; ++i) {
    const double dx = track[i].position.x - truth[i].position.x;
    const double dy = track[i].position.y - truth[i].position.y;
    const double dz = track[i].position.z - truth[i].position.z;
    double da = std::fmod(track[i].heading_deg - truth[i].heading_deg + 540.0, 360.0) - 180.0;
    horizontal[i] = std::hypot(dx, dy);
    sh += dx * dx + dy * dy;
    sv += dz * dz;
    sa += da * da;
    e.max_m = std::max(e.max_m, horizontal[i]);
  }
  e.rms_m = std::sqrt(sh / static_cast<double>(n));
  e.vertical_rms_m = std::sqrt(sv / static_cast<double>(n));
  e.heading_rms_deg = std::sqrt(sa / static_cast<double>(n));
  std::sort(horizontal.begin(), horizontal.end());
  e.p95_m = horizontal[std::min(n - 1, static_cast<std::size_t>(0.95 * static_cast<double>(n)))];
  return e;
}

namespace {

std::unique_ptr<mapping::OctreeMap> map_of(const PlacedSurvey& placed,
                                           const mapping::MapConfig& config, bool truth) {
  auto map = std::make_unique<mapping::OctreeMap>(config.map_params());
  mapping::SonarModel model(config.beam, map->scale(), map->resolution());
  for (const PlacedPing& p : placed.pings) {
    const PlacedRay& r = truth ? p.truth_ray : p.ray;
    if (model.accepts(r)) model.integrate_into(r, *map);
  }
  return map;
}

}  // namespace

std::unique_ptr<mapping::OctreeMap> map_of_raw(const PlacedSurvey& placed,
                                               const mapping::MapConfig& map) {
  return map_of(placed, map, false);
}

std::unique_ptr<mapping::OctreeMap> map_of_truth(const PlacedSurvey& placed,
                                                 const mapping::MapConfig& map) {
  return map_of(placed, map, true);
}

namespace {

// The scan graph (offline only): each mounting span solved as a whole, then its pings corrected.
LocaliseOutcome run_scan_graph(const PlacedSurvey& placed,
                               const mapping::localise::LocaliseConfig& config,
                               const mapping::MapConfig& map_config,
                               const LocaliseRunOptions& options) {
  LocaliseOutcome o;
  o.corrected_map = std::make_unique<mapping::OctreeMap>(map_config.map_params());
  mapping::SonarModel model(map_config.beam, o.corrected_map->scale(),
                            o.corrected_map->resolution());
  std::vector<mapping::BodyPose> raw_track, truth_track;
  std::size_t begin = 0;
  while (begin < placed.pings.size()) {
    std::size_t end = begin;
    std::vector<PlacedRay> rays;
    std::vector<mapping::pose::RovState> states;
    while (end < placed.pings.size() && placed.pings[end].span == placed.pings[begin].span) {
      const PlacedPing& p = placed.pings[end];
      mapping::pose::RovState state = p.state;
      if (options.from_truth) {
        state.position = p.truth.position;
        state.heading_deg = p.truth.heading_deg;
      }
      rays.push_back(options.from_truth ? p.truth_ray : p.ray);
      states.push_back(state);
      ++end;
    }
    const double t0 = thread_cpu_s();
    mapping::localise::ScanGraphReport report;
    const auto offsets =
        mapping::localise::solve_scan_graph(rays, states, config, map_config.map_params(), &report);
    o.filter_seconds += thread_cpu_s() - t0;
    o.scans += report.scans;
    o.scans_matched += report.pairs_matched;
    o.scans_one_direction += report.pairs_one_direction;
    {
      std::fprintf(stderr,
                   "  scan graph: %zu scans, %zu pairs tried, %zu matched (%zu one direction), "
                   "%zu down-weighted\n",
                   report.scans, report.pairs_tried, report.pairs_matched,
                   report.pairs_one_direction, report.pairs_down_weighted);
    }
    if (std::getenv("CAVEMAP_GRAPH_DEBUG") != nullptr) {
      // Each scan's true correction (the truth less the raw position, averaged over the scan)
      // beside the solved one; each pair's measurement beside the truth's difference.
      std::vector<mapping::Vec3> truth_of(report.nodes.size());
      for (std::size_t k = 0; k < report.nodes.size(); ++k) {
        const auto& n = report.nodes[k];
        mapping::Vec3 sum;
        for (std::size_t i = n.begin; i < n.end; ++i) {
          sum = sum + (placed.pings[begin + i].truth.position - states[i].position);
        }
        truth_of[k] = sum * (1.0 / static_cast<double>(n.end - n.begin));
        std::fprintf(stderr, "node %zu: truth %.2f %.2f solved %.2f %.2f\n", k, truth_of[k].x,
                     truth_of[k].y, n.correction.x, n.correction.y);
      }
      for (const auto& e : report.edges) {
        const mapping::Vec3 t = truth_of[e.later] - truth_of[e.earlier];
        std::fprintf(stderr,
                     "edge %zu-%zu (%d axes, weight %.2f): measured %.2f %.2f truth %.2f %.2f\n",
                     e.earlier, e.later, e.constrained_axes, e.weight, e.dx, e.dy, t.x, t.y);
      }
    }
    mapping::localise::PingLikelihood reader(config.likelihood, o.corrected_map->scale(),
                                             o.corrected_map->resolution());
    for (std::size_t i = 0; i < rays.size(); ++i) {
      PlacedRay corrected = mapping::localise::corrected_ray(rays[i], states[i], offsets[i]);
      corrected.reading = reader.read(rays[i]).reading;
      if (model.accepts(corrected)) model.integrate_into(corrected, *o.corrected_map);
      mapping::localise::LocaliserEstimate e;
      e.t_ns = states[i].t_ns;
      e.raw = states[i];
      e.corrected = mapping::localise::corrected_state(states[i], offsets[i]);
      e.offset = offsets[i];
      e.particles = 1;
      o.corrected_track.push_back(pose_of(e.corrected));
      raw_track.push_back(pose_of(states[i]));
      truth_track.push_back(placed.pings[begin + i].truth);
      o.estimates.push_back(e);
    }
    o.pings += rays.size();
    begin = end;
  }
  o.raw = track_error(raw_track, truth_track);
  o.corrected = track_error(o.corrected_track, truth_track);
  o.seconds_per_ping =
      placed.pings.empty() ? 0.0 : o.filter_seconds / static_cast<double>(placed.pings.size());
  return o;
}

}  // namespace

LocaliseOutcome run_localiser(const PlacedSurvey& placed,
                              const mapping::localise::LocaliseConfig& config,
                              const mapping::MapConfig& map_config,
                              const LocaliseRunOptions& options) {
  if (config.method == mapping::localise::LocaliseMethod::scan_graph) {
    mapping::localise::LocaliseConfig graph_config = config;
    mapping::localise::follow_sensor_model(graph_config.likelihood, map_config.beam);
    return run_scan_graph(placed, graph_config, map_config, options);
  }
  LocaliseOutcome o;
  // Rays that do not carry their reading are read as the map's sensor model reads them.
  mapping::localise::LocaliseConfig filter_config = config;
  mapping::localise::follow_sensor_model(filter_config.likelihood, map_config.beam);
  o.corrected_map = std::make_unique<mapping::OctreeMap>(map_config.map_params());
  // The served map and the particles' maps, each through the map's own sensor model.
  mapping::SonarModel model(map_config.beam, o.corrected_map->scale(),
                            o.corrected_map->resolution());
  mapping::SonarModel particle_model(map_config.beam, o.corrected_map->scale(),
                                     o.corrected_map->resolution());
  const mapping::localise::MapIntegrator integrate = [&particle_model](const PlacedRay& ray,
                                                                       mapping::OctreeMap& map) {
    return particle_model.accepts(ray) ? particle_model.integrate_into(ray, map) : std::uint64_t{0};
  };
  std::unique_ptr<mapping::localise::Localiser> filter;
  int span = -1;
  std::vector<mapping::BodyPose> raw_track, truth_track;
  PlacedRay corrected;
  const auto& live = mapping::octree_detail::live_counters();
  const auto finish_filter = [&] {
    if (!filter) return;
    filter->flush();
    o.pings += filter->stats().pings;
    o.weighed += filter->stats().weighed;
    o.resamplings += filter->stats().resamplings;
    o.scans += filter->stats().scans;
    o.scans_matched += filter->stats().scans_matched;
    o.scans_one_direction += filter->stats().scans_one_direction;
  };
  mapping::Vec3 scan_sum, scan_error;
  std::size_t scan_n = 0;
  bool report_frame = false;
  for (std::size_t i = 0; i < placed.pings.size(); ++i) {
    const PlacedPing& p = placed.pings[i];
    if (p.span != span) {
      finish_filter();
      filter.reset();
      filter = std::make_unique<mapping::localise::Localiser>(filter_config, integrate,
                                                              map_config.map_params());
      // A restarted daemon continues the saved map: the new filter localises against it.
      filter->start_from(o.corrected_map->snapshot());
      span = p.span;
    }
    const double t0 = thread_cpu_s();
    mapping::pose::RovState state = p.state;
    if (options.from_truth) {
      state.position = p.truth.position;
      state.heading_deg = p.truth.heading_deg;
    }
    const auto e = filter->on_ray(options.from_truth ? p.truth_ray : p.ray, state, &corrected);
    o.filter_seconds += thread_cpu_s() - t0;
    if (model.accepts(corrected)) model.integrate_into(corrected, *o.corrected_map);
    o.corrected_track.push_back(pose_of(e.corrected));
    raw_track.push_back(pose_of(state));
    truth_track.push_back(p.truth);
    o.estimates.push_back(e);
    if (std::getenv("CAVEMAP_LOCALISE_SCANS") != nullptr) {
      // The frame the scans are drawn in: the correction plus the scan's mean raw error, which a
      // right match keeps constant (with correction_smoothing_s 0, read one ping after a scan).
      if (report_frame) {
        std::fprintf(
            stderr,
            "  frame after scan: %.2f %.2f (offset %.2f %.2f, scan's mean raw error %.2f %.2f)\n",
            e.offset.shift.x + scan_error.x, e.offset.shift.y + scan_error.y, e.offset.shift.x,
            e.offset.shift.y, scan_error.x, scan_error.y);
        report_frame = false;
      }
      scan_sum = scan_sum + mapping::Vec3{p.state.position.x - p.truth.position.x,
                                          p.state.position.y - p.truth.position.y, 0.0};
      ++scan_n;
      if (e.scan_completed) {
        scan_error = scan_sum * (1.0 / static_cast<double>(scan_n));
        scan_sum = {};
        scan_n = 0;
        report_frame = true;
      }
    }
    if (e.scan_completed && std::getenv("CAVEMAP_LOCALISE_SCANS") != nullptr) {
      // One line per completed scan: what its match said, and the errors before and after.
      const auto& m = e.scan_match;
      std::fprintf(
          stderr,
          "  scan at ping %zu: %s, d %.2f %.2f m %.2f°, sigma %.2f/%.2f m (flat %.2f "
          "%.2f) %.2f°, overlap %.2f, %zu points; raw error %.2f %.2f, corrected %.2f "
          "%.2f\n",
          i, m ? std::string(mapping::localise::to_string(m->status)).c_str() : "not matched",
          m ? m->dx : 0.0, m ? m->dy : 0.0, m ? m->dheading_deg : 0.0, m ? m->sigma_sharp_m : 0.0,
          m ? m->sigma_flat_m : 0.0, m ? m->flat_axis.x : 0.0, m ? m->flat_axis.y : 0.0,
          m ? m->sigma_heading_deg : 0.0, m ? m->overlap : 0.0, m ? m->points : 0,
          p.state.position.x - p.truth.position.x, p.state.position.y - p.truth.position.y,
          e.corrected.position.x - p.truth.position.x, e.corrected.position.y - p.truth.position.y);
    }
    if (i % 500 == 0)
      o.peak_map_bytes = std::max<std::int64_t>(o.peak_map_bytes, live.bytes.load());
    if (options.progress && i % 2000 == 0) {
      std::fprintf(stderr,
                   "  ping %zu/%zu: raw %.2f m, corrected %.2f m, spread %.2f m, %zu particles, "
                   "%.2f ms/ping\n",
                   i, placed.pings.size(),
                   std::hypot(p.state.position.x - p.truth.position.x,
                              p.state.position.y - p.truth.position.y),
                   std::hypot(e.corrected.position.x - p.truth.position.x,
                              e.corrected.position.y - p.truth.position.y),
                   e.spread_horizontal_m, e.particles,
                   1e3 * o.filter_seconds / static_cast<double>(i + 1));
    }
  }
  finish_filter();
  if (filter) {
    if (const auto* best = filter->best()) {
      o.best_map = std::make_unique<mapping::OctreeMap>(best->map);
    }
  }
  o.raw = track_error(raw_track, truth_track);
  o.corrected = track_error(o.corrected_track, truth_track);
  o.seconds_per_ping =
      placed.pings.empty() ? 0.0 : o.filter_seconds / static_cast<double>(placed.pings.size());
  return o;
}

}  // namespace cavemap::test
