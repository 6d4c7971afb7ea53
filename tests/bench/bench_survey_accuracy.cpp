// survey_accuracy: how good a map the sonar model and the map can make of each world, with the
// ROV's pose known exactly: every ping of a survey rendered by the echo model at the head's true
// pose, placed with that pose, integrated by the daemon's map pipeline (MapBuilder, the default
// `map` configuration but for the near-field cut below), and measured against the ground truth
// (coverage and precision, docs/accuracy.md). The end-to-end figures through cavemapd, with the
// simulated GPS, tether and compass in the loop, come from tools/scripts/accuracy-figures.sh.
//
// The baseline in the same run is the same survey at echo noise 0 (a clean return): the ratio
// says how much of the map the noise costs.
//
//   cavemap-bench --quick --only survey_accuracy   (the short surveys)
//   cavemap-bench --only survey_accuracy           (the full surveys)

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
#include "cavemap/sim/world/world_sonar.hpp"

namespace cavemap::bench {
namespace {

namespace sw = sim::world;

// The head as the generated cavemapd configuration sets it up (survey_run.cpp): 300 bins of
// 0.1 m, 1.8 degree steps, continuous; 12.8 pings/s (seanet.md §12).
constexpr std::size_t kBins = 300;
constexpr double kBinLengthM = 0.1;
constexpr int kStepUnits = 32;  // 1.8 degrees in 1/16 gradian
constexpr double kPingsPerSecond = 12.8;
constexpr double kNearFieldCutM = 3.0;  // map.beam.min_range_m in the generated configuration

struct Figures {
  sw::AccuracyReport report;
  sw::AccuracyReport filled;  // the map merged with its fill layer (default FillParams)
  std::uint64_t pings = 0;
  std::uint64_t cells_filled = 0;
  double seconds = 0.0;
  double fill_seconds = 0.0;
};

Figures map_survey(const sw::World& world, std::shared_ptr<const sw::Survey> survey,
                   std::shared_ptr<const sw::World> world_ptr, double noise, double min_range_m,
                   const sw::TruthSurface& truth, double max_survey_s) {
  sw::EchoOptions echo;
  echo.noise_level = noise;
  const sw::WorldSonarView view(std::move(world_ptr), sw::EchoModel(echo),
                                sw::survey_head_pose(survey, 0, 1.0));
  mapping::MapConfig config;
  config.beam.min_range_m = min_range_m;
  mapping::MapBuilder builder(config);
  Figures f;
  const double end = std::min(survey->duration_s(), max_survey_s);
  int bearing = protocol::seanet::kBearingAhead;
  f.seconds = seconds([&] {
    for (double t = 0.0; t < end; t += 1.0 / kPingsPerSecond) {
      const double angle = (bearing - protocol::seanet::kBearingAhead) *
                           (2.0 * std::numbers::pi / protocol::seanet::kBearingUnitsPerTurn);
      const auto time_ns = static_cast<std::int64_t>(t * 1e9);
      mapping::PlacedRay ray;
      const sw::Beam beam = view.beam(angle, time_ns);
      ray.time_ns = time_ns;
      ray.origin = beam.origin;
      ray.direction = beam.direction;
      ray.plane_normal = beam.plane_normal;
      ray.bin_length_m = kBinLengthM;
      ray.intensities.resize(kBins);
      view.render(angle, static_cast<std::uint16_t>(bearing), kBinLengthM, time_ns, f.pings,
                  ray.intensities);
      builder.add(ray);
      ++f.pings;
      bearing = (bearing + kStepUnits) % protocol::seanet::kBearingUnitsPerTurn;
    }
  });
  mapping::OctreeMap& map = builder.finish();
  auto r = sw::map_accuracy(truth, map);
  if (r) f.report = *r;
  // After wall filling, as `cavemap fill MAP -o FILL --merged MERGED` does it (the defaults).
  const mapping::MapSnapshot measured = map.snapshot();
  mapping::FillResult fill;
  f.fill_seconds = seconds([&] { fill = mapping::fill_walls(measured, mapping::FillParams{}); });
  f.cells_filled = fill.stats.cells_filled;
  auto rf = sw::map_accuracy(truth, mapping::merge_fill(measured, fill.fill.snapshot()));
  if (rf) f.filled = *rf;
  (void)world;
  return f;
}

}  // namespace

CAVEMAP_BENCH(survey_accuracy) {
  const std::string survey_name = ctx.pick<std::string>("short", "short", "full");
  // tiny: the first minute of the pool survey, to prove it runs.
  const double max_s = ctx.pick(60.0, 1e9, 1e9);
  const std::vector<std::string> worlds = ctx.size() == Size::tiny
                                              ? std::vector<std::string>{"pool"}
                                              : std::vector<std::string>{"pool", "cave"};
  const std::vector<double> noises =
      ctx.pick(std::vector<double>{0.0, 1.0}, std::vector<double>{0.0, 0.5, 1.0, 2.0},
               std::vector<double>{0.0, 0.5, 1.0, 2.0});
  for (const std::string& name : worlds) {
    auto world = sw::make_world(name, 1).value();
    auto survey = sw::make_survey(*world, survey_name, 1).value();
    const sw::TruthSurface truth = sw::truth_of(*world, 0.1);
    double clean_coverage = 0.0, clean_precision = 0.0;
    for (const double noise : noises) {
      const Figures f = map_survey(*world, survey, world, noise, kNearFieldCutM, truth, max_s);
      if (noise == 0.0) {
        clean_coverage = f.report.coverage;
        clean_precision = f.report.precision;
      }
      const std::string what = fmt::format("{} {}, echo noise {}", name, survey_name, noise);
      ctx.row(what + ": coverage", 100 * f.report.coverage, "%",
              fmt::format("{} pings, ratio to noise 0: {:.2f}", f.pings,
                          clean_coverage > 0 ? f.report.coverage / clean_coverage : 0.0));
      ctx.row(what + ": precision", 100 * f.report.precision, "%",
              fmt::format("{} occupied cells, ratio to noise 0: {:.2f}", f.report.occupied_cells,
                          clean_precision > 0 ? f.report.precision / clean_precision : 0.0));
      ctx.row(what + ", after filling: coverage", 100 * f.filled.coverage, "%",
              fmt::format("{} cells filled in {:.2f} s, ratio to unfilled: {:.2f}", f.cells_filled,
                          f.fill_seconds,
                          f.report.coverage > 0 ? f.filled.coverage / f.report.coverage : 0.0));
      ctx.row(what + ", after filling: precision", 100 * f.filled.precision, "%",
              fmt::format("{} occupied cells, ratio to unfilled: {:.2f}", f.filled.occupied_cells,
                          f.report.precision > 0 ? f.filled.precision / f.report.precision : 0.0));
      ctx.metric(fmt::format("{}_noise_{}_coverage", name, noise), f.report.coverage);
      ctx.metric(fmt::format("{}_noise_{}_precision", name, noise), f.report.precision);
      ctx.metric(fmt::format("{}_noise_{}_filled_coverage", name, noise), f.filled.coverage);
      ctx.metric(fmt::format("{}_noise_{}_filled_precision", name, noise), f.filled.precision);
    }
    // The near-field cut at the default noise: the head's ring-down and near-field noise
    // (docs/worlds.md, Figure 20) against the first-strong-return rule of the beam model.
    if (ctx.size() == Size::tiny) continue;
    for (const double cut : {0.75, 1.5, 2.0}) {
      const Figures f = map_survey(*world, survey, world, 1.0, cut, truth, max_s);
      const std::string what =
          fmt::format("{} {}, echo noise 1, min_range_m {}", name, survey_name, cut);
      ctx.row(what + ": coverage", 100 * f.report.coverage, "%");
      ctx.row(what + ": precision", 100 * f.report.precision, "%",
              fmt::format("{} occupied cells", f.report.occupied_cells));
    }
  }
}

}  // namespace cavemap::bench
