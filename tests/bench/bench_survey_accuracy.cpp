// survey_accuracy: how good a map each sensor model makes of each world, with the ROV's pose
// known exactly. Every ping of a survey is rendered once by the echo model at the head's true
// pose and placed with that pose; the same rays then go through each model (mapping::MapBuilder,
// the code the daemon and `cavemap map` run) and each map is measured against the ground truth
// (docs/accuracy.md): coverage of the whole world, of the surface the scan planes could see and
// of the surface the whole fan could see (visibility.hpp), precision at 0.2, 0.5 and 1 m, the
// false positives by cause, the rays per second and the memory.
//
// The baseline in the same run is the thesis's slice model (map.beam.model "slice"): every row
// of the fan model says its ratio to it. The end-to-end figures through cavemapd, with the
// simulated GPS, tether and compass in the loop, come from `cavemap demo` and
// tools/scripts/accuracy-figures.sh.
//
//   cavemap-bench --quick --only survey_accuracy   (the pool's short survey, the cave's first 5
//   min) cavemap-bench --only survey_accuracy           (both short surveys whole, noise 0 and 1)

#include <cmath>
#include <memory>
#include <numbers>

#include <fmt/format.h>

#include "bench.hpp"
#include "cavemap/mapping/map_builder.hpp"
#include "cavemap/mapping/wall_fill.hpp"
#include "cavemap/protocol/seanet/message.hpp"
#include "cavemap/sim/world/map_accuracy.hpp"
#include "cavemap/sim/world/survey_run.hpp"
#include "cavemap/sim/world/visibility.hpp"
#include "cavemap/sim/world/world_sonar.hpp"

namespace cavemap::bench {
namespace {

namespace sw = sim::world;

// The head as the generated cavemapd configuration sets it up (survey_run.cpp): 300 bins of
// 0.1 m, on the nominal schedule (visibility.hpp: 1.8 degree steps, 12.8 pings/s).
constexpr std::size_t kBins = 300;
constexpr double kBinLengthM = 0.1;
// The slice model's near-field cut, as the generated configuration had it before the echo
// detector found the near field by itself.
constexpr double kSliceNearFieldCutM = 3.0;

struct Rendered {
  std::vector<mapping::PlacedRay> rays;
  std::vector<std::uint8_t> visibility;  // per truth sample (SurfaceVisibility::flags())
  double survey_s = 0.0;
  double in_plane_area_m2 = 0.0;
  double fan_area_m2 = 0.0;
};

// Renders the survey's pings (up to max_s of it) at the true pose, and what they could see.
Rendered render(std::shared_ptr<const sw::World> world, std::shared_ptr<const sw::Survey> survey,
                const sw::TruthSurface& truth, double noise, double max_s) {
  sw::EchoOptions echo;
  echo.noise_level = noise;
  const sw::WorldSonarView view(world, sw::EchoModel(echo), sw::survey_head_pose(survey, 0, 1.0));
  sw::SurfaceVisibility visible(*world, truth);
  Rendered r;
  r.survey_s = std::min(survey->duration_s(), max_s);
  int bearing = protocol::seanet::kBearingAhead;
  std::uint64_t n = 0;
  for (double t = 0.0; t < r.survey_s; t += 1.0 / sw::kNominalPingsPerSecond) {
    const double angle = (bearing - protocol::seanet::kBearingAhead) *
                         (2.0 * std::numbers::pi / protocol::seanet::kBearingUnitsPerTurn);
    const auto time_ns = static_cast<std::int64_t>(t * 1e9);
    const sw::Beam beam = view.beam(angle, time_ns);
    visible.add_ping(beam);
    mapping::PlacedRay ray;
    ray.time_ns = time_ns;
    ray.origin = beam.origin;
    ray.direction = beam.direction;
    ray.plane_normal = beam.plane_normal;
    ray.bin_length_m = kBinLengthM;
    ray.water_surface_z = truth.water_surface_z;  // the pose pipeline's, from the depth gauge
    ray.intensities.resize(kBins);
    view.render(angle, static_cast<std::uint16_t>(bearing), kBinLengthM, time_ns, n++,
                ray.intensities);
    r.rays.push_back(std::move(ray));
    bearing = (bearing + sw::kNominalStepUnits) % protocol::seanet::kBearingUnitsPerTurn;
  }
  r.visibility = visible.flags();
  r.in_plane_area_m2 = visible.area_m2(sw::kVisibleInPlane);
  r.fan_area_m2 = visible.area_m2(sw::kVisibleInFan);
  return r;
}

struct ModelRun {
  sw::AccuracyReport report;
  sw::AccuracyReport filled;  // merged with its fill layer (default FillParams)
  double seconds = 0.0;
  std::uint64_t cell_updates = 0;
  std::size_t bytes = 0;
};

enum class Model { slice, fan, fan_refined };

std::string_view name_of(Model m) {
  switch (m) {
    case Model::slice:
      return "slice";
    case Model::fan:
      return "fan";
    case Model::fan_refined:
      return "fan --refine";
  }
  return "?";
}

ModelRun run_model(Model model, const Rendered& in, const sw::TruthSurface& truth, bool fill) {
  mapping::MapConfig config;
  if (model == Model::slice) {
    config.beam.shape = mapping::BeamShape::slice;
    config.beam.min_range_m = kSliceNearFieldCutM;
  }
  ModelRun run;
  std::optional<mapping::MapBuilder> first(std::in_place, config);
  std::optional<mapping::MapBuilder> second;
  run.seconds = seconds([&] {
    for (const auto& ray : in.rays) first->add(ray);
    if (model != Model::fan_refined) return;
    second.emplace(config);
    second->judge_against(&first->finish());
    for (const auto& ray : in.rays) second->add(ray);
  });
  mapping::MapBuilder& done = second ? *second : *first;
  run.cell_updates = first->stats().cell_updates + (second ? second->stats().cell_updates : 0);
  mapping::OctreeMap& map = done.finish();
  run.bytes = map.stats().bytes;
  if (auto r = sw::map_accuracy(truth, map, &in.visibility)) run.report = *r;
  if (fill) {
    const mapping::MapSnapshot measured = map.snapshot();
    mapping::FillResult f = mapping::fill_walls(measured, mapping::FillParams{});
    if (auto r = sw::map_accuracy(truth, mapping::merge_fill(measured, f.fill.snapshot()),
                                  &in.visibility)) {
      run.filled = *r;
    }
  }
  return run;
}

double ratio(double a, double b) {
  return b > 0.0 ? a / b : 0.0;
}

void report(Context& ctx, const std::string& what, Model model, const ModelRun& r,
            const ModelRun& baseline, const Rendered& in) {
  const sw::AccuracyReport& a = r.report;
  const sw::AccuracyReport& b = baseline.report;
  const bool is_baseline = model == Model::slice;
  const auto vs = [&](double mine, double base) {
    return is_baseline ? std::string("the baseline")
                       : fmt::format("{:.2f}x slice", ratio(mine, base));
  };
  const std::string m = fmt::format("{}, {}", what, name_of(model));
  ctx.row(m + ": coverage, whole world", 100 * a.coverage, "%", vs(a.coverage, b.coverage));
  ctx.row(m + ": coverage, in-plane visible", 100 * a.coverage_in_plane, "%",
          fmt::format("of {:.0f} m2; {}", in.in_plane_area_m2,
                      vs(a.coverage_in_plane, b.coverage_in_plane)));
  ctx.row(m + ": coverage, fan visible", 100 * a.coverage_fan, "%",
          fmt::format("of {:.0f} m2; {}", in.fan_area_m2, vs(a.coverage_fan, b.coverage_fan)));
  for (std::size_t i = 0; i < sw::kPrecisionDistancesM.size(); ++i) {
    ctx.row(fmt::format("{}: precision at {} m", m, sw::kPrecisionDistancesM[i]),
            100 * a.precision_at[i], "%",
            i == 0 ? fmt::format("{} occupied cells; {}", a.occupied_cells,
                                 vs(a.precision_at[i], b.precision_at[i]))
                   : vs(a.precision_at[i], b.precision_at[i]));
  }
  const sw::FalsePositives& fp = a.false_positives;
  const double wrong = static_cast<double>(fp.above_water + fp.behind_wall + fp.open_water);
  ctx.row(m + ": false positives", wrong, "cells",
          fmt::format("above the water {:.0f} %, behind a wall or the floor {:.0f} %, in open "
                      "water {:.0f} %",
                      100 * ratio(static_cast<double>(fp.above_water), wrong),
                      100 * ratio(static_cast<double>(fp.behind_wall), wrong),
                      100 * ratio(static_cast<double>(fp.open_water), wrong)));
  const double rays_per_s = ratio(static_cast<double>(in.rays.size()), r.seconds);
  ctx.row(
      m + ": rays into the map", rays_per_s, "rays/s",
      fmt::format("{:.0f}x real time, {:.0f} cell updates a ray; {}", ratio(in.survey_s, r.seconds),
                  ratio(static_cast<double>(r.cell_updates), static_cast<double>(in.rays.size())),
                  vs(rays_per_s, ratio(static_cast<double>(in.rays.size()), baseline.seconds))));
  ctx.row(m + ": memory", static_cast<double>(r.bytes) / (1 << 20), "MiB",
          vs(static_cast<double>(r.bytes), static_cast<double>(baseline.bytes)));
  if (r.filled.occupied_cells > 0) {
    ctx.row(m + ", after filling: coverage, whole world", 100 * r.filled.coverage, "%",
            fmt::format("{:.2f}x unfilled", ratio(r.filled.coverage, a.coverage)));
    ctx.row(m + ", after filling: precision", 100 * r.filled.precision, "%",
            fmt::format("{:.2f}x unfilled", ratio(r.filled.precision, a.precision)));
  }
  const std::string key = fmt::format("{}_{}", what, name_of(model));
  std::string k;
  for (const char c : key) k += (std::isalnum(static_cast<unsigned char>(c)) != 0) ? c : '_';
  ctx.metric(k + "_coverage", a.coverage);
  ctx.metric(k + "_coverage_in_plane", a.coverage_in_plane);
  ctx.metric(k + "_coverage_fan", a.coverage_fan);
  ctx.metric(k + "_precision", a.precision);
  ctx.metric(k + "_rays_per_s", rays_per_s);
}

}  // namespace

CAVEMAP_BENCH(survey_accuracy) {
  // tiny: the first minute of the pool survey, to prove it runs.
  const double pool_s = ctx.pick(60.0, 1e9, 1e9);
  const double cave_s = ctx.pick(0.0, 300.0, 1e9);
  const std::vector<double> noises =
      ctx.pick(std::vector<double>{1.0}, std::vector<double>{1.0}, std::vector<double>{0.0, 1.0});
  for (const auto& [name, max_s] : {std::pair{std::string("pool"), pool_s}, {"cave", cave_s}}) {
    if (max_s <= 0.0) continue;
    std::shared_ptr<const sw::World> world = sw::make_world(name, 1).value();
    auto survey = sw::make_survey(*world, "short", 1).value();
    const sw::TruthSurface truth = sw::truth_of(*world, 0.1);
    for (const double noise : noises) {
      const Rendered in = render(world, survey, truth, noise, max_s);
      const std::string what = fmt::format(
          "{} short{}, echo noise {}", name,
          max_s < survey->duration_s() ? fmt::format(" (first {:.0f} s)", max_s) : std::string(),
          noise);
      const ModelRun slice = run_model(Model::slice, in, truth, false);
      report(ctx, what, Model::slice, slice, slice, in);
      report(ctx, what, Model::fan, run_model(Model::fan, in, truth, true), slice, in);
      if (ctx.size() != Size::tiny) {
        report(ctx, what, Model::fan_refined, run_model(Model::fan_refined, in, truth, false),
               slice, in);
      }
    }
  }
  ctx.note(
      "ideal pose; the same rendered rays through each model. Coverage in-plane / fan: of the "
      "surface a scan plane / the +-17.5 deg fan could see (docs/accuracy.md).");
}

}  // namespace cavemap::bench
