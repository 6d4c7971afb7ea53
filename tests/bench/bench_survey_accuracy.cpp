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
//                                                   min)
//   cavemap-bench --only survey_accuracy           (both short surveys whole, noise 0 and 1)
//
// For tuning the model (docs/accuracy.md, "Tuning"):
//   CAVEMAP_ACCURACY_MAP_JSON='{"beam":{"fan":{...}}}'  the `map` section the fan model runs with
//   CAVEMAP_ACCURACY_WORLDS=pool,cave                   which worlds
//   CAVEMAP_ACCURACY_CAVE_S=1e9                         how much of the cave's survey
//   CAVEMAP_ACCURACY_MODELS=fan                         which models (slice, fan, refine)
//   CAVEMAP_ACCURACY_CACHE=DIR                          keep the rendered pings there (rendering
//                                                       is most of the run's time)

#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <memory>
#include <numbers>
#include <optional>
#include <sstream>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "bench.hpp"
#include "binary_file.hpp"
#include "cavemap/mapping/map_builder.hpp"
#include "cavemap/mapping/map_config.hpp"
#include "cavemap/mapping/placed_ray_codec.hpp"
#include "cavemap/mapping/wall_fill.hpp"
#include "cavemap/protocol/common/config_reader.hpp"
#include "cavemap/protocol/common/enum_names.hpp"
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

// The cache of a render: its rays as the ray log's bytes, then the visibility flags.
constexpr std::uint32_t kCacheMagic = 0x41434331;  // "ACC1"

using test::get;
using test::put;

void save(const std::filesystem::path& file, const Rendered& r) {
  std::error_code ec;
  std::filesystem::create_directories(file.parent_path(), ec);
  std::ofstream out(file, std::ios::binary | std::ios::trunc);
  put(out, kCacheMagic);
  put(out, r.survey_s);
  put(out, r.in_plane_area_m2);
  put(out, r.fan_area_m2);
  put(out, static_cast<std::uint64_t>(r.rays.size()));
  for (const auto& ray : r.rays) {
    const std::vector<std::uint8_t> bytes = mapping::encode_placed_ray(ray);
    put(out, static_cast<std::uint32_t>(bytes.size()));
    out.write(reinterpret_cast<const char*>(bytes.data()),
              static_cast<std::streamsize>(bytes.size()));
  }
  put(out, static_cast<std::uint64_t>(r.visibility.size()));
  out.write(reinterpret_cast<const char*>(r.visibility.data()),
            static_cast<std::streamsize>(r.visibility.size()));
}

std::optional<Rendered> load(const std::filesystem::path& file) {
  std::ifstream in(file, std::ios::binary);
  Rendered r;
  std::uint32_t magic = 0;
  std::uint64_t n = 0;
  if (!get(in, magic) || magic != kCacheMagic || !get(in, r.survey_s) ||
      !get(in, r.in_plane_area_m2) || !get(in, r.fan_area_m2) || !get(in, n)) {
    return std::nullopt;
  }
  std::vector<std::uint8_t> bytes;
  for (std::uint64_t i = 0; i < n; ++i) {
    std::uint32_t size = 0;
    if (!get(in, size) || size > mapping::kPlacedRayHeaderBytes + mapping::kMaxPlacedRayBins) {
      return std::nullopt;
    }
    bytes.resize(size);
    if (!in.read(reinterpret_cast<char*>(bytes.data()), size)) return std::nullopt;
    auto ray = mapping::decode_placed_ray(bytes);
    if (!ray) return std::nullopt;
    r.rays.push_back(std::move(*ray));
  }
  if (!get(in, n) || n > (std::uint64_t{1} << 32)) return std::nullopt;
  r.visibility.resize(n);
  if (!in.read(reinterpret_cast<char*>(r.visibility.data()), static_cast<std::streamsize>(n))) {
    return std::nullopt;
  }
  return r;
}

Rendered rendered(std::shared_ptr<const sw::World> world, std::shared_ptr<const sw::Survey> survey,
                  const sw::TruthSurface& truth, double noise, double max_s) {
  const char* dir = std::getenv("CAVEMAP_ACCURACY_CACHE");
  if (dir == nullptr) return render(world, survey, truth, noise, max_s);
  const std::filesystem::path file =
      std::filesystem::path(dir) / fmt::format("rendered-{}-n{}-{:.0f}.bin", world->name(), noise,
                                               std::min(max_s, survey->duration_s()));
  if (auto cached = load(file)) return std::move(*cached);
  Rendered r = render(world, survey, truth, noise, max_s);
  save(file, r);
  return r;
}

// The `map` section the fan model runs with: the defaults, or CAVEMAP_ACCURACY_MAP_JSON.
mapping::MapConfig fan_config() {
  nlohmann::json j = nlohmann::json::object();
  if (const char* text = std::getenv("CAVEMAP_ACCURACY_MAP_JSON")) j = nlohmann::json::parse(text);
  protocol::ConfigNode node(j, "map");
  return mapping::parse_map_config(node);
}

std::vector<std::string> listed(const char* variable, std::vector<std::string> fallback) {
  const char* text = std::getenv(variable);
  if (text == nullptr) return fallback;
  std::vector<std::string> out;
  std::stringstream s(text);
  for (std::string item; std::getline(s, item, ',');) out.push_back(item);
  return out;
}

bool has(const std::vector<std::string>& list, const std::string& item) {
  return std::find(list.begin(), list.end(), item) != list.end();
}

// CAVEMAP_ACCURACY_DIAG: where each ping's arc updates fall against the world's walls, by the
// elevation in the fan they were met at and by range (a tuning aid: which part of the arc makes
// the wrong cells).
void arc_diagnostic(const sw::World& world, const sw::TruthSurface& truth, const Rendered& in,
                    const mapping::MapConfig& config) {
  mapping::OctreeMap map(config.map_params());
  mapping::FanModel fan(config.beam.fan, map.scale(), config.resolution_m);
  constexpr int kPsiBuckets = 10, kRangeBuckets = 6;
  struct Tally {
    double n = 0, front = 0, behind = 0, weight = 0, weight_wrong = 0;
  };
  std::array<Tally, kPsiBuckets> by_psi{};
  std::array<Tally, kRangeBuckets> by_range{};
  // The occupied updates more than 0.2 m inside a wall or the floor, by what the ping's axis
  // met first (world.cast: a wall, the floor or the water surface): a return from beyond it, at
  // the range of the path mirrored in it and on to the next, is a reflection the map took for a
  // wall (the pool's tiled
  // end wall, met at 55-65 degrees from every station, returns nothing the detector sees and
  // sends the beam on to a side wall).
  enum Behind : std::uint8_t { kAxisOpen, kAtAxisWall, kMirrorPath, kBeyondOther, kBehindKinds };
  std::array<double, kBehindKinds> behind_by{};
  const double half = 0.5 * config.beam.fan.out_of_plane_width_deg;
  for (const auto& ray : in.rays) {
    fan.integrate_into(ray, map);
    const double max_range = ray.bin_length_m * static_cast<double>(ray.intensities.size());
    const std::optional<sw::Hit> axis = world.cast(ray.origin, ray.direction, max_range);
    std::optional<double> mirrored;  // the range of the path mirrored in the axis's wall
    if (axis) {
      const mapping::Vec3 n = axis->normal;
      const mapping::Vec3 d2 = ray.direction - n * (2.0 * mapping::dot(ray.direction, n));
      if (auto next = world.cast(axis->point + n * 0.01, d2, max_range)) {
        mirrored = axis->range_m + next->range_m;
      }
    }
    for (const auto& c : fan.last_arc()) {
      if (c.delta <= 0) continue;
      const mapping::Vec3 centre{(c.key.x + 0.5) * config.resolution_m,
                                 (c.key.y + 0.5) * config.resolution_m,
                                 (c.key.z + 0.5) * config.resolution_m};
      const double d = world.wall_signed_distance(centre);
      if (d < -0.2) {
        const double r = mapping::norm(centre - ray.origin);
        const Behind kind = !axis                                       ? kAxisOpen
                            : r < axis->range_m + 0.3                   ? kAtAxisWall
                            : mirrored && std::abs(r - *mirrored) < 0.5 ? kMirrorPath
                                                                        : kBeyondOther;
        behind_by[kind] += 1;
      }
      const double psi = std::abs(static_cast<double>(c.psi)) * 180.0 / std::numbers::pi;
      const int b = std::clamp(static_cast<int>(psi / half * kPsiBuckets), 0, kPsiBuckets - 1);
      const double range = mapping::norm(centre - ray.origin);
      const int rb = std::clamp(static_cast<int>(range / 5.0), 0, kRangeBuckets - 1);
      for (Tally* t :
           {&by_psi[static_cast<std::size_t>(b)], &by_range[static_cast<std::size_t>(rb)]}) {
        t->n += 1;
        t->front += d > 0.2 ? 1 : 0;
        t->behind += d < -0.2 ? 1 : 0;
        t->weight += c.delta;
        t->weight_wrong += std::abs(d) > 0.2 ? c.delta : 0;
      }
    }
  }
  const auto print = [](const char* what, double lo, double step, const auto& tallies) {
    for (std::size_t i = 0; i < tallies.size(); ++i) {
      const Tally& t = tallies[i];
      if (t.n == 0) continue;
      fmt::print(
          "  {} {:5.1f}..{:5.1f}: {:8.0f} updates, {:4.1f} % in front, {:4.1f} % behind, "
          "{:4.1f} % of the weight wrong\n",
          what, lo + step * static_cast<double>(i), lo + step * static_cast<double>(i + 1), t.n,
          100 * t.front / t.n, 100 * t.behind / t.n, 100 * t.weight_wrong / t.weight);
    }
  };
  print("|psi| deg", 0.0, half / kPsiBuckets, by_psi);
  print("range m  ", 0.0, 5.0, by_range);
  double behind = 0;
  for (const double n : behind_by) behind += n;
  if (behind > 0) {
    fmt::print(
        "  {:.0f} updates behind a wall or the floor: the axis met nothing {:.1f} %; at or "
        "before the boundary the axis met (a wall, the floor or the water surface) {:.1f} %; "
        "beyond it, at the range of the path mirrored in it and on to the next {:.1f} %, "
        "elsewhere {:.1f} %\n",
        behind, 100 * behind_by[kAxisOpen] / behind, 100 * behind_by[kAtAxisWall] / behind,
        100 * behind_by[kMirrorPath] / behind, 100 * behind_by[kBeyondOther] / behind);
  }
  // The in-plane-visible surface the map misses: what the map holds within the two cells.
  const double res = config.resolution_m;
  std::array<double, 6> missed{};  // never seen; p < .2; < .33; < .45; <= .5 (seen); covered
  std::array<double, 3> unseen_by_kind{};  // floor, ceiling, wall
  for (std::size_t i = 0; i < truth.samples.size(); ++i) {
    if ((in.visibility[i] & sw::kVisibleInPlane) == 0) continue;
    const mapping::Vec3 q = truth.samples[i].point;
    const mapping::CellKey c{static_cast<std::int32_t>(std::floor(q.x / res)),
                             static_cast<std::int32_t>(std::floor(q.y / res)),
                             static_cast<std::int32_t>(std::floor(q.z / res))};
    int best = -1;
    bool seen = false;
    for (int dz = -2; dz <= 2; ++dz) {
      for (int dy = -2; dy <= 2; ++dy) {
        for (int dx = -2; dx <= 2; ++dx) {
          const mapping::CellKey k{c.x + dx, c.y + dy, c.z + dz};
          const mapping::Vec3 centre{(k.x + 0.5) * res, (k.y + 0.5) * res, (k.z + 0.5) * res};
          if (mapping::norm(centre - q) > 2 * res) continue;
          const std::uint8_t v = map.get(k);
          if (v != mapping::kUnknownCell) seen = true;
          if (v != mapping::kUnknownCell) best = std::max(best, static_cast<int>(v));
        }
      }
    }
    const double a = truth.samples[i].area_m2;
    if (!seen) {
      missed[0] += a;
      const mapping::Vec3 n = truth.samples[i].normal;
      unseen_by_kind[n.z > 0.7 ? 0 : n.z < -0.7 ? 1 : 2] += a;
      continue;
    }
    const double p = map.scale().probability(static_cast<std::uint8_t>(best));
    missed[best > mapping::kUnknownCell ? 5 : p < 0.2 ? 1 : p < 0.33 ? 2 : p < 0.45 ? 3 : 4] += a;
  }
  double total = 0;
  for (const double a : missed) total += a;
  fmt::print(
      "  in-plane visible {:.0f} m2: covered {:.1f} %, never seen {:.1f} %, best cell p < 0.2 "
      "{:.1f} %, < 0.33 {:.1f} %, < 0.45 {:.1f} %, <= 0.5 {:.1f} %\n",
      total, 100 * missed[5] / total, 100 * missed[0] / total, 100 * missed[1] / total,
      100 * missed[2] / total, 100 * missed[3] / total, 100 * missed[4] / total);
  fmt::print("  never seen: floor {:.1f} m2, ceiling {:.1f} m2, walls {:.1f} m2\n",
             unseen_by_kind[0], unseen_by_kind[1], unseen_by_kind[2]);
}

struct ModelRun {
  sw::AccuracyReport report;
  sw::AccuracyReport filled;  // merged with its fill layer (default FillParams)
  double seconds = 0.0;
  std::uint64_t cell_updates = 0;
  std::size_t bytes = 0;
};

enum class Model : std::uint8_t { slice, fan, fan_refined, count_ };
constexpr EnumNames<Model, 3> kModelNames{{{
    {Model::slice, "slice"},
    {Model::fan, "fan"},
    {Model::fan_refined, "fan --refine"},
}}};
static_assert(kModelNames.names_each_value_once(static_cast<std::size_t>(Model::count_)));

std::string_view name_of(Model m) {
  return kModelNames.name(m);
}

ModelRun run_model(Model model, const Rendered& in, const sw::TruthSurface& truth, bool fill) {
  mapping::MapConfig config = model == Model::slice ? mapping::MapConfig{} : fan_config();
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
    if (is_baseline) return std::string("the baseline");
    return baseline.seconds > 0.0 ? fmt::format("{:.2f}x slice", ratio(mine, base))
                                  : std::string("slice not run");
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
  double cave_s = ctx.pick(0.0, 300.0, 1e9);
  if (const char* c = std::getenv("CAVEMAP_ACCURACY_CAVE_S")) cave_s = std::atof(c);
  const std::vector<std::string> worlds = listed("CAVEMAP_ACCURACY_WORLDS", {"pool", "cave"});
  const std::vector<std::string> models =
      listed("CAVEMAP_ACCURACY_MODELS", {"slice", "fan", "refine"});
  const std::vector<double> noises =
      ctx.pick(std::vector<double>{1.0}, std::vector<double>{1.0}, std::vector<double>{0.0, 1.0});
  for (const auto& [name, max_s] : {std::pair{std::string("pool"), pool_s}, {"cave", cave_s}}) {
    if (max_s <= 0.0 || !has(worlds, name)) continue;
    std::shared_ptr<const sw::World> world = sw::make_world(name, 1).value();
    auto survey = sw::make_survey(*world, "short", 1).value();
    const sw::TruthSurface truth = sw::truth_of(*world, 0.1);
    for (const double noise : noises) {
      const Rendered in = rendered(world, survey, truth, noise, max_s);
      const std::string what = fmt::format(
          "{} short{}, echo noise {}", name,
          max_s < survey->duration_s() ? fmt::format(" (first {:.0f} s)", max_s) : std::string(),
          noise);
      // The slice model is the baseline every other row is measured against.
      const ModelRun slice =
          has(models, "slice") ? run_model(Model::slice, in, truth, false) : ModelRun{};
      if (has(models, "slice")) report(ctx, what, Model::slice, slice, slice, in);
      if (std::getenv("CAVEMAP_ACCURACY_DIAG") != nullptr) {
        fmt::print("{}: the arcs' updates against the walls\n", what);
        arc_diagnostic(*world, truth, in, fan_config());
      }
      if (has(models, "fan")) {
        report(ctx, what, Model::fan, run_model(Model::fan, in, truth, true), slice, in);
      }
      if (ctx.size() != Size::tiny && has(models, "refine")) {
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
