#include "map_localise.hpp"

#include <chrono>
#include <cstdio>
#include <fstream>
#include <memory>
#include <vector>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "cavemap/daemon/config.hpp"
#include "cavemap/mapping/localise/localiser.hpp"
#include "cavemap/mapping/localise/scan_graph.hpp"
#include "cavemap/mapping/map_builder.hpp"
#include "cavemap/mapping/map_file.hpp"
#include "cavemap/mapping/pose/pose_pipeline.hpp"
#include "cavemap/mapping/sonar_model.hpp"
#include "cavemap/protocol/common/config_reader.hpp"
#include "log_records.hpp"
#include "map_refine.hpp"
#include "mapped_file.hpp"
#include "subcommands.hpp"

namespace cavemap::tools {
namespace {

namespace loc = mapping::localise;

nlohmann::json read_json_file(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw CommandError(fmt::format("{}: cannot open", path));
  const nlohmann::json j = nlohmann::json::parse(in, nullptr, false, /*ignore_comments=*/true);
  if (j.is_discarded() || !j.is_object())
    throw CommandError(fmt::format("{}: not valid JSON", path));
  return j;
}

// The log's config with the sections a re-run may change taken from `override`.
nlohmann::json effective_config(nlohmann::json logged, const std::optional<nlohmann::json>& o,
                                const MapLocaliseOptions& options) {
  if (o) {
    for (const char* key : {"pose", "map", "localise"}) {
      if (o->contains(key)) {
        logged[key] = o->at(key);
      } else {
        logged.erase(key);
      }
    }
  }
  if (options.seed) logged["localise"]["seed"] = *options.seed;
  if (options.particles) logged["localise"]["particles"] = *options.particles;
  return logged;
}

// One daemon run: its pose estimator and its filter, the filter starting from the map so far.
struct RunPipeline {
  std::unique_ptr<mapping::pose::PosePipeline> pose;
  std::unique_ptr<mapping::SonarModel> particle_model;
  std::unique_ptr<loc::Localiser> filter;  // none with the scan graph, which solves the run ...
  loc::LocaliseConfig localise;
  std::vector<mapping::PlacedRay> rays;  // ... from all its rays, once they are in
  std::vector<mapping::pose::RovState> states;
};

}  // namespace

int run_map_localise(const MapLocaliseOptions& o) {
  const auto t0 = std::chrono::steady_clock::now();
  std::optional<nlohmann::json> override_config;
  if (!o.config.empty()) override_config = read_json_file(o.config);
  std::unique_ptr<std::ofstream> track;
  if (!o.track.empty()) {
    track = std::make_unique<std::ofstream>(o.track);
    if (!*track) throw CommandError(fmt::format("{}: cannot create", o.track));
    *track << "utc_ns,raw_x,raw_y,raw_z,raw_heading,x,y,z,heading,spread_horizontal_m,"
              "spread_heading_deg,effective_particles\n";
  }

  std::optional<mapping::MapBuilder> builder;
  std::optional<nlohmann::json> previous_config;
  RunPipeline run;
  std::uint64_t rays = 0, weighed = 0, resamplings = 0, runs = 0;
  double spread_sum = 0.0, offset_sum = 0.0;
  std::int64_t covered_ns = 0;
  mapping::PlacedRay corrected;
  std::vector<mapping::PlacedRay> kept;  // the corrected rays, for the second pass of --refine
  std::optional<mapping::MapConfig> map_config;

  const auto write_track = [&](const mapping::PlacedRay& ray, const mapping::pose::RovState& state,
                               const loc::LocaliserEstimate& e) {
    ++rays;
    spread_sum += e.spread_horizontal_m;
    offset_sum += std::hypot(e.offset.shift.x, e.offset.shift.y);
    if (!track) return;
    *track << fmt::format(
        "{},{:.3f},{:.3f},{:.3f},{:.2f},{:.3f},{:.3f},{:.3f},{:.2f},{:.3f},"
        "{:.2f},{:.1f}\n",
        ray.time_ns, state.position.x, state.position.y, state.position.z, state.heading_deg,
        e.corrected.position.x, e.corrected.position.y, e.corrected.position.z,
        e.corrected.heading_deg, e.spread_horizontal_m, e.spread_heading_deg,
        e.effective_particles);
  };
  const auto finish_run = [&] {
    if (!run.pose) return;
    run.pose->flush();
    if (run.filter) {
      weighed += run.filter->stats().weighed;
      resamplings += run.filter->stats().resamplings;
    } else {
      loc::ScanGraphReport report;
      const mapping::MapParams params = builder->map().params();
      const std::vector<loc::PoseOffset> offsets =
          loc::solve_scan_graph(run.rays, run.states, run.localise, params, &report);
      // Each ray read once by a detector of this run's own, as the daemon's ray road reads it.
      loc::PingLikelihood reader(run.localise.likelihood, params.scale, params.resolution_m);
      weighed += report.pairs_matched;
      for (std::size_t i = 0; i < run.rays.size(); ++i) {
        loc::LocaliserEstimate e;
        e.offset = offsets[i];
        e.corrected = loc::corrected_state(run.states[i], offsets[i]);
        e.particles = 1;
        e.effective_particles = 1.0;
        mapping::PlacedRay placed = loc::corrected_ray(run.rays[i], run.states[i], offsets[i]);
        placed.reading = reader.read(run.rays[i]).reading;
        builder->add(placed);
        if (o.refine) kept.push_back(std::move(placed));
        write_track(run.rays[i], run.states[i], e);
      }
      std::fprintf(stderr,
                   "cavemap map: scan graph: %zu scans, %zu pairs matched (%zu across one "
                   "direction only, %zu down-weighted) of %zu tried%s\n",
                   report.scans, report.pairs_matched, report.pairs_one_direction,
                   report.pairs_down_weighted, report.pairs_tried,
                   report.failed_solves > 0 ? "; a block's system was not definite" : "");
    }
    run = {};
  };

  for (const std::string& input : o.inputs) {
    auto file = MappedFile::open(input);
    if (!file) throw CommandError(file.error());
    auto log_run = read_log_run(file->bytes());
    if (!log_run) throw CommandError(fmt::format("{}: {}", input, log_run.error()));
    if (!log_run->complete) {
      std::fprintf(stderr, "cavemap map: %s is unfinished; using what it holds\n", input.c_str());
    }
    if (!log_run->config) {
      throw CommandError(fmt::format(
          "{}: no config event (the devices' drivers and their settings are not known)", input));
    }
    const nlohmann::json config_json = effective_config(*log_run->config, override_config, o);
    auto config = daemon::parse_config(config_json.dump());
    if (!config) throw CommandError(fmt::format("{}: {}", input, config.error()));
    loc::LocaliseConfig localise;
    {
      const nlohmann::json section = config_json.value("localise", nlohmann::json::object());
      protocol::ConfigNode node(section, "localise");
      localise = loc::parse_localise_config(node);
    }
    // Rays are read as the map's sensor model reads them (the ray road's detector, the no-return
    // rule).
    loc::follow_sensor_model(localise.likelihood, config->map.beam);
    // A live map in a continued frame: the estimator re-runs in the same frame.
    if (log_run->anchor && !config->pose.anchor) {
      mapping::pose::GeoAnchor a;
      a.lat_deg = log_run->anchor->lat_deg;
      a.lon_deg = log_run->anchor->lon_deg;
      a.height_m = log_run->anchor->height_m;
      a.source = "log";
      config->pose.anchor = a;
    }
    if (!builder) {
      map_config = config->map;
      builder.emplace(config->map);
      if (log_run->anchor && !builder->map().params().anchor) {
        builder->map().set_anchor(log_run->anchor);
      }
    }
    // Another daemon run (its config differs): a new estimator and filter, as cavemapd restarts.
    if (!previous_config || *previous_config != config_json) {
      finish_run();
      ++runs;
      previous_config = config_json;
      run.pose = std::make_unique<mapping::pose::PosePipeline>(config->pose);
      const mapping::MapParams params = builder->map().params();
      run.particle_model = std::make_unique<mapping::SonarModel>(config->map.beam, params.scale,
                                                                 params.resolution_m);
      mapping::SonarModel* model = run.particle_model.get();
      run.localise = localise;
      mapping::pose::PosePipeline* pose = run.pose.get();
      if (localise.method == loc::LocaliseMethod::scan_graph) {
        // Every ray of the run is held until the run ends: the graph is solved over them all.
        pose->add_ray_sink([&, pose](const mapping::PlacedRay& ray) {
          run.rays.push_back(ray);
          run.states.push_back(*pose->last_placed_state());
        });
      } else {
        run.filter = std::make_unique<loc::Localiser>(
            localise,
            [model](const mapping::PlacedRay& ray, mapping::OctreeMap& map) {
              return model->accepts(ray) ? model->integrate_into(ray, map) : std::uint64_t{0};
            },
            params);
        run.filter->start_from(builder->map().snapshot());
        loc::Localiser* filter = run.filter.get();
        pose->add_ray_sink([&, pose, filter](const mapping::PlacedRay& ray) {
          const mapping::pose::RovState& state = *pose->last_placed_state();
          const loc::LocaliserEstimate e = filter->on_ray(ray, state, &corrected);
          builder->add(corrected);
          if (o.refine) kept.push_back(corrected);
          write_track(ray, state, e);
        });
      }
    }
    auto replayed = replay_log_records(
        file->bytes(), config_json, [&](std::string_view device, const protocol::Record& record) {
          run.pose->ingest(device, record);
        });
    if (!replayed) throw CommandError(fmt::format("{}: {}", input, replayed.error()));
    covered_ns += replayed->last_steady_ns - replayed->first_steady_ns;
  }
  finish_run();
  if (rays == 0) {
    throw CommandError(
        fmt::format("{}: no sonar ping could be placed (no sonar bytes, or no position fix)",
                    o.inputs.front()));
  }
  std::optional<mapping::MapBuilder> refined;
  mapping::OctreeMap& map =
      o.refine ? refine_pass(*map_config, *builder, kept, refined) : builder->finish();
  auto saved = mapping::save_map(map.snapshot(), o.output);
  if (!saved) throw CommandError(saved.error());
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  const double logged_s = static_cast<double>(covered_ns) * 1e-9;
  const mapping::MapStats st = map.stats(true);
  std::printf(
      "%s: %llu rays localised in %llu run(s)%s (%llu weighed, %llu resamplings), mean correction "
      "%.2f m, mean spread %.2f m, %llu known cells, %.1f s for %.0f s of log (%.1fx real "
      "time)\n",
      o.output.c_str(), static_cast<unsigned long long>(rays),
      static_cast<unsigned long long>(runs), o.refine ? ", two passes" : "",
      static_cast<unsigned long long>(weighed), static_cast<unsigned long long>(resamplings),
      offset_sum / static_cast<double>(rays), spread_sum / static_cast<double>(rays),
      static_cast<unsigned long long>(st.known_cells), seconds, logged_s,
      seconds > 0.0 ? logged_s / seconds : 0.0);
  return 0;
}

}  // namespace cavemap::tools
