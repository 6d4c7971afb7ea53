// localise: the particle filter against the map on the simulated surveys (docs/localisation.md).
// Each world's short survey (echo noise 1, the worlds' position error model) is played through
// the pose estimator without devices (sim/world/survey_feed.hpp); its raw rays go through the
// filter at 10, 100 (and 1000) particles. Reported per world and particle count, beside the
// uncorrected estimate's figures measured in the same run (the baseline):
//   - the corrected track's horizontal error against the truth: RMS and 95th percentile;
//   - the time per ping (thread CPU time in the filter) and the ratio to the sonar's period;
//   - the peak memory of every map alive (the octree's live counters);
//   - the map accuracy (coverage, precision) of the served map (corrected rays), the best
//     particle's map, the raw map and the ideal-pose map.
//
//   cavemap-bench --quick --only localise   (10 and 100 particles)
//   cavemap-bench --only localise           (10, 100 and 1000)
//
// CAVEMAP_LOCALISE_CACHE=DIR keeps the placed rays of each survey (rendering the echoes is the
// slow part) for the next run; the file is named by the survey's options only, so empty DIR
// after changing the simulator or the pose estimator (a day-old cache moved the Kalman filter's
// cave figure from 2.48 to 2.77 m, docs/localisation.md); CAVEMAP_LOCALISE_JSON='{"particles":
// ...}' overrides the filter's settings (the `localise` config section, e.g. '{"method":
// "scan_match"}'); CAVEMAP_LOCALISE_WORLDS=cave picks worlds, CAVEMAP_LOCALISE_COUNTS=10,100
// particle counts; CAVEMAP_LOCALISE_SCANS=1 prints each completed scan's match (the scan matcher),
// CAVEMAP_LOCALISE_TRACK=PREFIX the tracks, and CAVEMAP_LOCALISE_FROM_TRUTH=1 feeds the filter
// every ping at its true pose: the position error is then what the filter itself adds.
// CAVEMAP_LOCALISE_SURVEY=full picks the survey (short by default).
// CAVEMAP_LOCALISE_SMOOTH_S=2,5 also maps the raw rays with their horizontal positions replaced
// by a centred moving average over ±each many seconds (within a mounting span), and reports that
// track's error and map beside the raw ones: what a two-sided smoother of the pose would give
// (docs/localisation.md, "Smoothing the raw track, measured": the track improves, the maps do
// not).

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "bench.hpp"
#include "cavemap/mapping/localise/localise_config.hpp"
#include "cavemap/mapping/localise/pose_offset.hpp"
#include "cavemap/protocol/common/config_reader.hpp"
#include "cavemap/sim/world/map_accuracy.hpp"
#include "localise_run.hpp"

namespace cavemap::bench {
namespace {

namespace sw = sim::world;

mapping::localise::LocaliseConfig filter_config(std::uint32_t particles) {
  nlohmann::json j = nlohmann::json::object();
  if (const char* text = std::getenv("CAVEMAP_LOCALISE_JSON")) j = nlohmann::json::parse(text);
  if (!j.contains("particles")) j["particles"] = particles;
  protocol::ConfigNode node(j, "localise");
  return mapping::localise::parse_localise_config(node);
}

std::string survey_name() {
  const char* s = std::getenv("CAVEMAP_LOCALISE_SURVEY");
  return s != nullptr ? s : "short";
}

std::vector<std::string> worlds(const Context& ctx) {
  if (const char* w = std::getenv("CAVEMAP_LOCALISE_WORLDS")) {
    std::vector<std::string> out;
    std::stringstream s(w);
    for (std::string item; std::getline(s, item, ',');) out.push_back(item);
    return out;
  }
  return ctx.size() == Size::tiny ? std::vector<std::string>{"pool"}
                                  : std::vector<std::string>{"pool", "cave"};
}

// The placed survey's track (each ping's state) against the truth.
test::TrackError error_of(const test::PlacedSurvey& s) {
  std::vector<mapping::BodyPose> track, truth;
  for (const auto& ping : s.pings) {
    mapping::BodyPose b = ping.truth;
    b.position = ping.state.position;
    b.heading_deg = ping.state.heading_deg;
    track.push_back(b);
    truth.push_back(ping.truth);
  }
  return test::track_error(track, truth);
}

// The placed survey with each ray moved horizontally to the centred average of the raw track
// over ±half_window_s (the pings of its own mounting span).
test::PlacedSurvey smoothed(const test::PlacedSurvey& in, double half_window_s) {
  test::PlacedSurvey out = in;
  const auto& p = in.pings;
  const auto window_ns = static_cast<std::int64_t>(half_window_s * 1e9);
  std::size_t lo = 0, hi = 0;
  double sx = 0.0, sy = 0.0;
  for (std::size_t i = 0; i < p.size(); ++i) {
    const std::int64_t t = p[i].state.t_ns;
    while (hi < p.size() && p[hi].span == p[i].span && p[hi].state.t_ns <= t + window_ns) {
      sx += p[hi].state.position.x;
      sy += p[hi].state.position.y;
      ++hi;
    }
    while (lo < i && (p[lo].span != p[i].span || p[lo].state.t_ns < t - window_ns)) {
      sx -= p[lo].state.position.x;
      sy -= p[lo].state.position.y;
      ++lo;
    }
    const double n = static_cast<double>(hi - lo);
    const mapping::Vec3 shift{sx / n - p[i].state.position.x, sy / n - p[i].state.position.y, 0.0};
    out.pings[i].ray.origin = out.pings[i].ray.origin + shift;
    out.pings[i].state.position = out.pings[i].state.position + shift;
  }
  return out;
}

// The floor of a first dive: the sonar tells the map's parts apart but not where the whole map
// lies, which only the GPS and the tether say (docs/localisation.md, "The floor a first dive
// cannot go below"). So the best any estimator can do is know the ROV's motion exactly and
// place the whole track by averaging the raw track's error: the survey's mean error offline
// (`causal` false), the mean of the errors so far live (`causal` true). The placed survey with
// each ray (and state) at the head's true pose shifted horizontally by that mean.
test::PlacedSurvey at_the_floor(const test::PlacedSurvey& in, bool causal) {
  test::PlacedSurvey out = in;
  const auto& p = in.pings;
  double mean_x = 0.0, mean_y = 0.0;
  if (!causal) {
    for (const auto& ping : p) {
      mean_x += ping.state.position.x - ping.truth.position.x;
      mean_y += ping.state.position.y - ping.truth.position.y;
    }
    mean_x /= std::max<double>(1.0, static_cast<double>(p.size()));
    mean_y /= std::max<double>(1.0, static_cast<double>(p.size()));
  }
  double sum_x = 0.0, sum_y = 0.0;
  for (std::size_t i = 0; i < p.size(); ++i) {
    if (causal) {
      sum_x += p[i].state.position.x - p[i].truth.position.x;
      sum_y += p[i].state.position.y - p[i].truth.position.y;
      mean_x = sum_x / static_cast<double>(i + 1);
      mean_y = sum_y / static_cast<double>(i + 1);
    }
    const mapping::Vec3 shift{mean_x, mean_y, 0.0};
    out.pings[i].ray = p[i].truth_ray;
    out.pings[i].ray.origin = p[i].truth_ray.origin + shift;
    out.pings[i].state.position = p[i].truth.position + shift;
    out.pings[i].state.heading_deg = p[i].truth.heading_deg;
  }
  return out;
}

// What no first dive can observe taken out (see at_the_floor): the survey with each ray placed at
// the raw pose corrected by `offsets` (none: the raw track), then all moved horizontally by the
// mean of that track's error against the truth. Its map scores the track's consistency, walls
// drawn once or twice, apart from where the whole map lies; its track's error is the error
// about the mean.
test::PlacedSurvey without_mean_error(const test::PlacedSurvey& in,
                                      const std::vector<mapping::localise::PoseOffset>& offsets) {
  const auto& p = in.pings;
  const auto offset_of = [&](std::size_t i) {
    return i < offsets.size() ? offsets[i] : mapping::localise::PoseOffset{};
  };
  double mean_x = 0.0, mean_y = 0.0;
  for (std::size_t i = 0; i < p.size(); ++i) {
    const auto state = mapping::localise::corrected_state(p[i].state, offset_of(i));
    mean_x += state.position.x - p[i].truth.position.x;
    mean_y += state.position.y - p[i].truth.position.y;
  }
  mean_x /= std::max<double>(1.0, static_cast<double>(p.size()));
  mean_y /= std::max<double>(1.0, static_cast<double>(p.size()));
  test::PlacedSurvey out = in;
  for (std::size_t i = 0; i < p.size(); ++i) {
    mapping::localise::PoseOffset o = offset_of(i);
    o.shift = o.shift - mapping::Vec3{mean_x, mean_y, 0.0};
    out.pings[i].ray = mapping::localise::corrected_ray(p[i].ray, p[i].state, o);
    out.pings[i].state = mapping::localise::corrected_state(p[i].state, o);
  }
  return out;
}

}  // namespace

CAVEMAP_BENCH(localise) {
  std::optional<std::filesystem::path> cache;
  if (const char* c = std::getenv("CAVEMAP_LOCALISE_CACHE")) cache = c;
  std::vector<std::uint32_t> counts =
      ctx.pick(std::vector<std::uint32_t>{10}, std::vector<std::uint32_t>{10, 100},
               std::vector<std::uint32_t>{10, 100, 1000});
  if (const char* c = std::getenv("CAVEMAP_LOCALISE_COUNTS")) {
    counts.clear();
    std::stringstream s(c);
    for (std::string item; std::getline(s, item, ',');) {
      counts.push_back(static_cast<std::uint32_t>(std::stoul(item)));
    }
  }
  test::LocaliseRunOptions run_options;
  run_options.progress = std::getenv("CAVEMAP_LOCALISE_PROGRESS") != nullptr;
  run_options.from_truth = std::getenv("CAVEMAP_LOCALISE_FROM_TRUTH") != nullptr;
  for (const std::string& name : worlds(ctx)) {
    sw::SurveyRunOptions run;
    run.world = name;
    run.survey = survey_name();
    sw::SurveyFeedOptions fo;
    if (ctx.size() == Size::tiny) fo.end_s = 60.0;
    auto feed = sw::SurveyFeed::create(run, fo).value();
    const auto pose = test::survey_pose_config(*feed);
    const auto map_config = test::survey_map_config(*feed);
    test::PlacedSurvey placed;
    const double place_s = seconds([&] { placed = test::place_survey(*feed, pose, cache); });
    const double sonar_period_s =
        placed.survey_s / std::max(1.0, static_cast<double>(placed.pings.size()));
    ctx.note(fmt::format("{} {}: {} pings placed ({} unknown) over {:.0f} s of survey in {:.1f} s",
                         name, survey_name(), placed.pings.size(), placed.unknown, placed.survey_s,
                         place_s));
    const sw::TruthSurface truth = sw::truth_of(feed->world(), 0.1);
    const auto accuracy = [&](const mapping::OctreeMap& m) {
      return sw::map_accuracy(truth, m).value_or(sw::AccuracyReport{});
    };
    const sw::AccuracyReport ideal = accuracy(*test::map_of_truth(placed, map_config));
    const sw::AccuracyReport raw = accuracy(*test::map_of_raw(placed, map_config));
    const std::string w = fmt::format("{} {}{}", name, survey_name(),
                                      run_options.from_truth ? ", from the true pose" : "");
    ctx.row(w + ", ideal pose: coverage / precision", 100 * ideal.coverage, "%",
            fmt::format("precision {:.1f} %", 100 * ideal.precision));
    ctx.row(w + ", uncorrected: coverage / precision", 100 * raw.coverage, "%",
            fmt::format("precision {:.1f} %", 100 * raw.precision));
    {
      const test::TrackError e = error_of(placed);
      ctx.row(w + ", uncorrected: position error RMS", e.rms_m, "m",
              fmt::format("95th percentile {:.2f} m", e.p95_m));
    }
    const test::PlacedSurvey raw_moved = without_mean_error(placed, {});
    const test::TrackError raw_about_mean = error_of(raw_moved);
    const sw::AccuracyReport raw_consistent = accuracy(*test::map_of_raw(raw_moved, map_config));
    ctx.row(w + ", uncorrected, its mean error taken out: position error RMS", raw_about_mean.rms_m,
            "m", fmt::format("95th percentile {:.2f} m", raw_about_mean.p95_m));
    ctx.row(w + ", uncorrected, its mean error taken out: coverage / precision",
            100 * raw_consistent.coverage, "%",
            fmt::format("precision {:.1f} %", 100 * raw_consistent.precision));
    for (const bool causal : {false, true}) {
      const test::PlacedSurvey floor = at_the_floor(placed, causal);
      const test::TrackError e = error_of(floor);
      const sw::AccuracyReport a = accuracy(*test::map_of_raw(floor, map_config));
      const std::string what = fmt::format(
          "{}, the floor {}", w,
          causal ? "live (the mean error so far)" : "offline (the survey's mean error)");
      ctx.row(what + ": position error RMS", e.rms_m, "m",
              fmt::format("95th percentile {:.2f} m; exact motion, placed by the GPS and tether",
                          e.p95_m));
      ctx.row(what + ": coverage / precision", 100 * a.coverage, "%",
              fmt::format("precision {:.1f} %", 100 * a.precision));
      ctx.metric(fmt::format("{}_floor_{}_rms_m", name, causal ? "live" : "offline"), e.rms_m);
    }
    if (const char* smooth = std::getenv("CAVEMAP_LOCALISE_SMOOTH_S")) {
      std::stringstream list(smooth);
      for (std::string item; std::getline(list, item, ',');) {
        const double half = std::stod(item);
        const test::PlacedSurvey moved = smoothed(placed, half);
        const test::TrackError e = error_of(moved);
        const sw::AccuracyReport a = accuracy(*test::map_of_raw(moved, map_config));
        const std::string what = fmt::format("{}, raw track averaged over +-{} s", w, item);
        ctx.row(what + ": position error RMS", e.rms_m, "m",
                fmt::format("95th percentile {:.2f} m", e.p95_m));
        ctx.row(what + ": coverage / precision", 100 * a.coverage, "%",
                fmt::format("precision {:.1f} %", 100 * a.precision));
      }
    }
    for (const std::uint32_t n : counts) {
      const auto config = filter_config(n);
      const test::LocaliseOutcome o = test::run_localiser(placed, config, map_config, run_options);
      const std::string what = fmt::format("{}, {} particles", w, config.particles);
      if (const char* dump = std::getenv("CAVEMAP_LOCALISE_TRACK")) {
        // One line per ping: time, span, truth, raw and corrected x y heading, spread, N_eff.
        std::FILE* f = std::fopen(fmt::format("{}-{}-{}.csv", dump, name, n).c_str(), "w");
        for (std::size_t i = 0; f != nullptr && i < o.estimates.size(); ++i) {
          const auto& p = placed.pings[i];
          const auto& e = o.estimates[i];
          std::fprintf(f, "%.2f,%d,%.3f,%.3f,%.2f,%.3f,%.3f,%.2f,%.3f,%.3f,%.2f,%.3f,%.1f,%d\n",
                       feed->survey_s(p.state.t_ns), p.span, p.truth.position.x, p.truth.position.y,
                       p.truth.heading_deg, p.state.position.x, p.state.position.y,
                       p.state.heading_deg, e.corrected.position.x, e.corrected.position.y,
                       e.corrected.heading_deg, e.spread_horizontal_m, e.effective_particles,
                       e.weighed ? 1 : 0);
        }
        if (f != nullptr) std::fclose(f);
      }
      ctx.row(what + ": position error RMS", o.corrected.rms_m, "m",
              fmt::format("uncorrected {:.2f} m (ratio {:.2f}); 95th percentile {:.2f} m, "
                          "uncorrected {:.2f} m; heading RMS {:.2f}° (uncorrected {:.2f}°)",
                          o.raw.rms_m, o.raw.rms_m > 0 ? o.corrected.rms_m / o.raw.rms_m : 0.0,
                          o.corrected.p95_m, o.raw.p95_m, o.corrected.heading_rms_deg,
                          o.raw.heading_rms_deg));
      ctx.row(what + ": time per ping", 1e3 * o.seconds_per_ping, "ms",
              fmt::format("{:.3f} of the sonar's period ({:.1f} ms); {} weighed, {} resamplings",
                          o.seconds_per_ping / sonar_period_s, 1e3 * sonar_period_s, o.weighed,
                          o.resamplings));
      if (config.method == mapping::localise::LocaliseMethod::scan_match) {
        ctx.row(what + ": scans matched", static_cast<double>(o.scans_matched), "",
                fmt::format("of {} completed; {} across one direction only", o.scans,
                            o.scans_one_direction));
      }
      ctx.row(what + ": peak map memory", static_cast<double>(o.peak_map_bytes) / (1 << 20), "MiB",
              "every map alive: the particles' and the served map");
      const sw::AccuracyReport served = accuracy(*o.corrected_map);
      ctx.row(what + ": served map coverage / precision", 100 * served.coverage, "%",
              fmt::format("precision {:.1f} % (uncorrected {:.1f} / {:.1f} %, ideal {:.1f} / "
                          "{:.1f} %)",
                          100 * served.precision, 100 * raw.coverage, 100 * raw.precision,
                          100 * ideal.coverage, 100 * ideal.precision));
      {
        std::vector<mapping::localise::PoseOffset> offsets;
        for (const auto& e : o.estimates) offsets.push_back(e.offset);
        const test::PlacedSurvey moved = without_mean_error(placed, offsets);
        const test::TrackError about_mean = error_of(moved);
        const sw::AccuracyReport consistent = accuracy(*test::map_of_raw(moved, map_config));
        ctx.row(what + ", its mean error taken out: position error RMS", about_mean.rms_m, "m",
                fmt::format("uncorrected {:.2f} m", raw_about_mean.rms_m));
        ctx.row(what + ", its mean error taken out: coverage / precision",
                100 * consistent.coverage, "%",
                fmt::format("precision {:.1f} % (uncorrected {:.1f} / {:.1f} %)",
                            100 * consistent.precision, 100 * raw_consistent.coverage,
                            100 * raw_consistent.precision));
      }
      if (o.best_map) {
        const sw::AccuracyReport best = accuracy(*o.best_map);
        ctx.row(what + ": best particle's map coverage / precision", 100 * best.coverage, "%",
                fmt::format("precision {:.1f} %", 100 * best.precision));
      }
      const std::string key = fmt::format("{}_{}", name, config.particles);
      ctx.metric(key + "_rms_m", o.corrected.rms_m);
      ctx.metric(key + "_raw_rms_m", o.raw.rms_m);
      ctx.metric(key + "_ms_per_ping", 1e3 * o.seconds_per_ping);
      ctx.metric(key + "_coverage", served.coverage);
      ctx.metric(key + "_precision", served.precision);
    }
  }
}

}  // namespace cavemap::bench
