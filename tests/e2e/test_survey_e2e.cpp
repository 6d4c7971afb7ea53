// The end-to-end survey: `cavemap demo` runs the short pool survey through the real
// cavemapd over pseudo-terminals (the simulated head, ROV, tether and GPS of `cavemap sim`),
// restarting it once when the head is remounted. One run is shared by the tests below:
//
//  - Accuracy: the map the daemon saved, measured here independently of the demo against the
//    pool's ground truth, has coverage and precision above the thresholds docs/accuracy.md
//    derives from measured runs; the demo's own summary agrees with that measurement.
//  - Outputs: the demo wrote its exports, the acquisition logs and a summary that names all four
//    devices streaming.
//  - Decoding: every device of the daemon's log decodes with `cavemap decode --device D` alone.
//  - Reproducibility: `cavemap map <the daemon's logs> -o offline.cvm` rebuilds the map the
//    daemon saved: the same map parameters (resolution, log-odds scale, anchor) and brick size,
//    the same bricks in the same order, every cell byte for byte. The header's version counter
//    counts the daemon's publications and is not compared.
//  - Georeferencing (docs/georeferencing.md): a true wall point the map found lands within one
//    cell of its UTM position (PROJ's, not cavemap's) in the plan-view GeoTIFF, as GDAL reads
//    it, and in the UTM PLY as CloudCompare loads it with its global shift; the ROV track
//    exported from the logs' /pose follows the simulator's true track.
//
// CAVEMAP_E2E_SPEED overrides the survey speed (default 6: about 75 s of survey; 4 under ASan).
// CAVEMAP_E2E_CONFIG_SIGMA_SCALE mis-sets the daemon's GPS and tether sigma by that factor (the
// robustness runs of docs/accuracy.md: 0.5 and 2 pass the same thresholds).

#include <gtest/gtest.h>

#include <algorithm>
#include <cstdlib>
#include <fstream>
#include <iostream>
#include <limits>
#include <memory>
#include <vector>

#include <fmt/format.h>
#include <nlohmann/json.hpp>
#include <tl/expected.hpp>

#include <GeographicLib/LocalCartesian.hpp>

#include "cavemap/mapping/map_file.hpp"
#include "cavemap/sim/child_process.hpp"
#include "cavemap/sim/world/map_accuracy.hpp"
#include "cavemap/sim/world/survey_run.hpp"
#include "georef_checks.hpp"
#include "map_contents.hpp"
#include "test_support.hpp"

using namespace cavemap;
namespace fs = std::filesystem;
namespace sw = sim::world;
using namespace std::chrono_literals;

namespace {

// Thresholds for the short pool survey at the default noise (docs/accuracy.md, "The e2e
// thresholds": measured figures less a margin for run-to-run variation).
constexpr double kMinCoverage = 0.22;         // measured 0.280 (ideal pose: 0.288)
constexpr double kMinCoverageInPlane = 0.59;  // of what a scan plane could see: measured 0.736
constexpr double kMinCoverageFan = 0.35;      // of what the whole fan could see: measured 0.440
constexpr double kMinPrecision = 0.66;        // measured 0.823 (ideal pose: 0.910)
// Wall filling joins scan planes; the fan model's map already spreads each return over the fan,
// so filling adds little (measured 1.02x the coverage, precision 0.820): it must not lose
// coverage, and what it adds must stay near the walls.
constexpr double kMinFillCoverageGain = 1.0;
constexpr double kMinFilledPrecision = 0.65;
// What filling may cost in precision: measured 0.2-1.3 points in the pool (docs/accuracy.md).
constexpr double kMaxFillPrecisionLoss = 0.03;
// The second pass from the logs (`cavemap map --refine`, run by the demo) refuses what the live
// map took before it knew better (the floor seen late, from the vertical scans): it must be
// sharper than the live map by this much, and keep this share of its in-plane coverage
// (measured: docs/accuracy.md, "A second pass, end to end").
constexpr double kMinRefinedPrecisionGain = 0.02;
constexpr double kMinRefinedInPlaneShare = 0.9;
// The scan graph's map (`cavemap map --localise --refine`, run by the demo) against the second
// pass over the logged rays in the same run: measured at 6x 0.884 against 0.869 precision and
// 0.747 against 0.737 in-plane; at 4x (the demo's speed) 0.902 against 0.885 and 0.782 against
// 0.759 (docs/accuracy.md, "The scan graph, end to end"). The bounds catch a graph that moves
// whole scans wrongly (with the time constants left at 1x it measured 0.815 at 6x).
constexpr double kMaxGraphPrecisionLoss = 0.02;
constexpr double kMinGraphPrecision = 0.80;
constexpr double kMaxGraphInPlaneLoss = 0.03;
// The share of the commanded pings the simulated head may lose by rendering late.
constexpr double kMaxLostPings = 0.05;

// Under AddressSanitizer the survey runs at 4x: at 6x the sanitized daemon falls behind and the
// head is commanded a quarter fewer pings (4,746), at 4x 5 % fewer (5,811; 161 s against 214 s
// at 3x). The simulated worlds are optimised in that build (tools/CMakeLists.txt), so the head
// keeps up (none lost) and the same thresholds apply: measured at 4x coverage 0.288, in-plane
// 0.771, precision 0.840.
constexpr const char* kDefaultSpeed = test::kAddressSanitized ? "4" : "6";
// The demo's second pass over the logs (see SetUpTestSuite).
constexpr bool kRefine = !test::kAddressSanitized;

std::string speed() {
  const char* s = std::getenv("CAVEMAP_E2E_SPEED");
  return s != nullptr && *s != '\0' ? s : kDefaultSpeed;
}

std::string config_sigma_scale() {
  const char* s = std::getenv("CAVEMAP_E2E_CONFIG_SIGMA_SCALE");
  return s != nullptr && *s != '\0' ? s : "1";
}

struct DemoRun {
  test::TempDir dir;
  fs::path out;
  int exit_code = -1;
  nlohmann::json summary;
};

DemoRun* g_run = nullptr;

class SurveyE2e : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    g_run = new DemoRun;
    g_run->out = g_run->dir / "demo";
    std::vector<std::string> args{(test::bin_dir() / "cavemap").string(),
                                  "demo",
                                  "--world",
                                  "pool",
                                  "--survey",
                                  "short",
                                  "--speed",
                                  speed(),
                                  "--config-sigma-scale",
                                  config_sigma_scale(),
                                  "--out",
                                  g_run->out.string(),
                                  "--quiet"};
    // Under ASan the second pass takes 45 s more of both cores; its code runs under ASan in the
    // fan model's unit tests (FanModel.TwoMapsJudgeByThePriorAndWriteTheTarget).
    if (!kRefine) args.push_back("--no-refine");
    auto child = sim::ChildProcess::spawn(args, {}, g_run->dir / "demo.out");
    ASSERT_TRUE(child) << child.error();
    // 7.3 min of survey at 6x is 73 s; the rest is start-up, the restart and the measure. The
    // sanitizer build needs longer (docs/testing.md).
    const auto rc = child->wait_for(280s);
    ASSERT_TRUE(rc) << "cavemap demo did not finish in 280 s";
    g_run->exit_code = *rc;
    std::ifstream in(g_run->out / "summary.json");
    g_run->summary = nlohmann::json::parse(in, nullptr, false);
  }
  static void TearDownTestSuite() {
    delete g_run;
    g_run = nullptr;
  }
  void SetUp() override {
    ASSERT_NE(g_run, nullptr);
    ASSERT_EQ(g_run->exit_code, 0)
        << test::read_file(g_run->dir / "demo.out") << test::read_file(g_run->out / "cavemapd.log");
    ASSERT_TRUE(g_run->summary.is_object());
  }
  static fs::path out() { return g_run->out; }
};

std::vector<fs::path> log_files(const fs::path& dir) {
  std::vector<fs::path> files;
  for (const auto& e : fs::directory_iterator(dir)) {
    if (e.path().extension() == ".mcap") files.push_back(e.path());
  }
  std::sort(files.begin(), files.end());
  return files;
}

// A map file of the demo's measured here against the world's ground truth (the truth.json the
// demo wrote), not taken from the demo's summary.
tl::expected<sw::AccuracyReport, std::string> measured(const fs::path& map_file) {
  auto truth_file = sw::read_truth(g_run->out / "truth.json");
  if (!truth_file) return tl::unexpected(truth_file.error());
  auto map = mapping::load_map<mapping::OctreeMap::kBrickLog2>(map_file);
  if (!map) return tl::unexpected(fmt::format("{}: {}", map_file.string(), map.error()));
  return sw::map_accuracy(sw::truth_of(*truth_file->world, map->resolution()), *map);
}

}  // namespace

// A method the daemon does not have is refused before anything starts, naming the option.
TEST(DemoOptions, RefusesAnUnknownLocaliseMethod) {
  test::TempDir dir;
  auto child = sim::ChildProcess::spawn({(test::bin_dir() / "cavemap").string(), "demo",
                                         "--localise", "guess", "--out", (dir / "demo").string()},
                                        {}, dir / "demo.out");
  ASSERT_TRUE(child) << child.error();
  const auto rc = child->wait_for(30s);
  ASSERT_TRUE(rc);
  EXPECT_NE(*rc, 0);
  EXPECT_NE(test::read_file(dir / "demo.out").find("--localise"), std::string::npos)
      << test::read_file(dir / "demo.out");
  EXPECT_FALSE(fs::exists(dir / "demo" / "cavemapd-1.json"));
}

TEST_F(SurveyE2e, TheMapMeetsTheAccuracyThresholds) {
  auto acc = measured(out() / "state" / "map.cvm");
  ASSERT_TRUE(acc) << acc.error();
  RecordProperty("coverage", std::to_string(acc->coverage));
  RecordProperty("precision", std::to_string(acc->precision));
  std::printf("coverage %.4f, precision %.4f, %zu occupied cells\n", acc->coverage, acc->precision,
              acc->occupied_cells);
  EXPECT_GE(acc->coverage, kMinCoverage);
  EXPECT_GE(acc->precision, kMinPrecision);
  // Of the surface the survey could see (the demo works it out from the survey's ping schedule).
  const double in_plane = g_run->summary["accuracy"]["coverage_in_plane"].get<double>();
  const double fan = g_run->summary["accuracy"]["coverage_fan"].get<double>();
  std::printf("coverage of the in-plane-visible surface %.4f, of the fan-visible %.4f\n", in_plane,
              fan);
  EXPECT_GE(in_plane, kMinCoverageInPlane);
  EXPECT_GE(fan, kMinCoverageFan);
  EXPECT_GT(g_run->summary["accuracy"]["in_plane_area_m2"].get<double>(), 50.0);
  // The demo reports the same measure.
  EXPECT_NEAR(g_run->summary["accuracy"]["coverage"].get<double>(), acc->coverage, 1e-12);
  EXPECT_NEAR(g_run->summary["accuracy"]["precision"].get<double>(), acc->precision, 1e-12);
  EXPECT_EQ(g_run->summary["accuracy"]["occupied_cells"].get<std::size_t>(), acc->occupied_cells);
}

// Wall filling (cavemap fill with its defaults, run by the demo) joins the scan planes: the
// merged map covers more of the true wall than the measured one, and what the fill invents stays
// near the walls (docs/accuracy.md, "After wall filling").
TEST_F(SurveyE2e, WallFillingRaisesCoverageAndKeepsPrecision) {
  auto before = measured(out() / "state" / "map.cvm");
  ASSERT_TRUE(before) << before.error();
  auto after = measured(out() / "map-filled.cvm");
  ASSERT_TRUE(after) << after.error();
  std::printf("after filling: coverage %.4f (before %.4f), precision %.4f (before %.4f)\n",
              after->coverage, before->coverage, after->precision, before->precision);
  EXPECT_GE(after->coverage, before->coverage * kMinFillCoverageGain);
  EXPECT_GE(after->precision, kMinFilledPrecision);
  EXPECT_GE(after->precision, before->precision - kMaxFillPrecisionLoss)
      << "filling drew cells away from the walls";
  // Filling only adds cells where the measured map knows nothing.
  EXPECT_GT(after->occupied_cells, before->occupied_cells);
  const nlohmann::json& f = g_run->summary["accuracy_filled"];
  EXPECT_NEAR(f["coverage"].get<double>(), after->coverage, 1e-12);
  EXPECT_NEAR(f["precision"].get<double>(), after->precision, 1e-12);
  EXPECT_GT(f["cells_filled"].get<std::uint64_t>(), 0u);
}

// The map re-made from the acquisition logs with a second pass; the demo's summary must report
// the same figures as the test measures.
TEST_F(SurveyE2e, TheSecondPassFromTheLogsIsSharperThanTheLiveMap) {
  if (!kRefine) GTEST_SKIP() << "the sanitizer build's demo runs without the second pass";
  auto before = measured(out() / "state" / "map.cvm");
  ASSERT_TRUE(before) << before.error();
  auto after = measured(out() / "map-refined.cvm");
  ASSERT_TRUE(after) << after.error();
  const nlohmann::json& r = g_run->summary["accuracy_refined"];
  const double in_plane_live = g_run->summary["accuracy"]["coverage_in_plane"].get<double>();
  const double in_plane = r["coverage_in_plane"].get<double>();
  std::printf(
      "second pass: coverage %.4f (live %.4f), precision %.4f (live %.4f), in-plane %.4f (live "
      "%.4f), fan-visible %.4f\n",
      after->coverage, before->coverage, after->precision, before->precision, in_plane,
      in_plane_live, r["coverage_fan"].get<double>());
  EXPECT_GE(after->precision, before->precision + kMinRefinedPrecisionGain);
  EXPECT_GE(in_plane, in_plane_live * kMinRefinedInPlaneShare);
  EXPECT_GE(after->coverage, kMinCoverage);
  EXPECT_NEAR(r["coverage"].get<double>(), after->coverage, 1e-12);
  EXPECT_NEAR(r["precision"].get<double>(), after->precision, 1e-12);
  EXPECT_EQ(r["occupied_cells"].get<std::size_t>(), after->occupied_cells);
  // Fewer cells, not more: the second pass only withholds what the first pass refutes.
  EXPECT_LT(after->occupied_cells, before->occupied_cells);
}

// The map re-placed by the scan graph and re-made in two passes (`cavemap map --localise
// --refine`, run by the demo): the pose error between stations, which the live map and the
// second pass keep, is what the graph takes out; it must not be less sharp than the second pass
// nor cover less, beyond a run's variation.
TEST_F(SurveyE2e, TheScanGraphsMapIsAsSharpAsTheSecondPassAndCoversAsMuch) {
  if (!kRefine) GTEST_SKIP() << "the sanitizer build's demo runs without the passes from the logs";
  auto refined = measured(out() / "map-refined.cvm");
  ASSERT_TRUE(refined) << refined.error();
  auto graph = measured(out() / "map-graph.cvm");
  ASSERT_TRUE(graph) << graph.error();
  const nlohmann::json& g = g_run->summary["accuracy_graph"];
  const nlohmann::json& r = g_run->summary["accuracy_refined"];
  std::printf(
      "scan graph, two passes: coverage %.4f (second pass %.4f), precision %.4f (%.4f), in-plane "
      "%.4f (%.4f), fan-visible %.4f (%.4f)\n",
      graph->coverage, refined->coverage, graph->precision, refined->precision,
      g["coverage_in_plane"].get<double>(), r["coverage_in_plane"].get<double>(),
      g["coverage_fan"].get<double>(), r["coverage_fan"].get<double>());
  EXPECT_GE(graph->precision, refined->precision - kMaxGraphPrecisionLoss);
  EXPECT_GE(graph->precision, kMinGraphPrecision);
  EXPECT_GE(g["coverage_in_plane"].get<double>(),
            r["coverage_in_plane"].get<double>() - kMaxGraphInPlaneLoss);
  // The graph did something: its pairs matched (the horizontal scans' run).
  EXPECT_GT(test::scan_graph_pairs_matched(test::read_file(out() / "graph.log")), 0);
  EXPECT_NEAR(g["precision"].get<double>(), graph->precision, 1e-12);
  EXPECT_NEAR(g["coverage"].get<double>(), graph->coverage, 1e-12);
}

TEST_F(SurveyE2e, EveryDeviceStreamedAndTheOutputsAreWritten) {
  const nlohmann::json& s = g_run->summary;
  std::vector<std::string> names;
  for (const auto& d : s["devices"]) {
    names.push_back(d["name"].get<std::string>());
    EXPECT_EQ(d["state"], "streaming") << d.dump();
    EXPECT_GT(d["frames"].get<std::uint64_t>(), 0u) << d.dump();
  }
  std::sort(names.begin(), names.end());
  EXPECT_EQ(names, (std::vector<std::string>{"gps", "rov", "sonar", "tether"}));
  EXPECT_EQ(s["daemon_starts"], 2) << "one start per sonar mounting";
  // The live localisation is off unless asked for (--localise), and the daemon was told so.
  EXPECT_EQ(s["localise"], "off");
  {
    std::ifstream in(out() / "cavemapd-1.json");
    const nlohmann::json config = nlohmann::json::parse(in, nullptr, false);
    ASSERT_TRUE(config.is_object());
    EXPECT_FALSE(config.contains("localise") && config["localise"].contains("live"))
        << config["localise"].dump();
  }
  EXPECT_GT(s["rays"]["integrated"].get<std::uint64_t>(), 1000u);
  EXPECT_EQ(s["rays"]["dropped"].get<std::uint64_t>(), 0u);
  // Every ray the pose estimator placed reached the map, those placed and integrated while the
  // daemon stopped included (the summary's totals are each run's last words).
  EXPECT_EQ(
      s["rays"]["integrated"].get<std::uint64_t>() + s["rays"]["dropped"].get<std::uint64_t>(),
      s["rays"]["placed"].get<std::uint64_t>())
      << s["rays"].dump();
  EXPECT_EQ(log_files(out() / "logs").size(), 2u) << "one acquisition log per daemon start";
  for (const char* f : {"map.ply", "map.bt", "slice-z.png", "slice-x.png", "slice-y.png",
                        "fill.cvm", "map-filled.cvm", "map-filled.ply"}) {
    ASSERT_TRUE(fs::exists(out() / f)) << f;
    EXPECT_GT(fs::file_size(out() / f), 100u) << f;
  }
  for (const char* f :
       {"map-refined.cvm", "slice-z-refined.png", "map-graph.cvm", "slice-z-graph.png"}) {
    EXPECT_EQ(fs::exists(out() / f), kRefine) << f;
  }
  EXPECT_EQ(s.contains("accuracy_refined"), kRefine);
  EXPECT_EQ(s.contains("accuracy_graph"), kRefine);
}

// Every device of a log the daemon wrote decodes with `cavemap decode LOG --device D` and no
// other flag: the driver the log names (nmea-gps, kcf-tether, ...) decodes as its wire format.
TEST_F(SurveyE2e, EveryDeviceOfTheDaemonsLogDecodesWithNoExtraFlags) {
  const std::vector<fs::path> logs = log_files(out() / "logs");
  ASSERT_FALSE(logs.empty());
  for (const char* device : {"sonar", "rov", "tether", "gps"}) {
    const std::string text = test::run_cavemap({"decode", logs[0].string(), "--device", device},
                                               g_run->dir / (std::string(device) + ".decode"));
    ASSERT_FALSE(text.empty()) << device;
    const auto last = text.rfind('{');
    const auto summary = nlohmann::json::parse(text.substr(last), nullptr, false);
    ASSERT_TRUE(summary.is_object()) << device << ": " << text.substr(last);
    EXPECT_EQ(summary["type"], "summary") << device;
    EXPECT_GT(summary["records"].get<std::uint64_t>(), 10u) << device << ": " << summary.dump();
    EXPECT_GT(summary["bytes"].get<std::uint64_t>(), 0u) << device;
  }
}

TEST_F(SurveyE2e, TheSimulatedHeadKeptUpWithTheSurvey) {
  // A head whose echo model falls behind the speed sends fewer pings than the survey commanded,
  // and the map then depends on the machine's load rather than on the survey.
  const nlohmann::json& sonar = g_run->summary["simulator"]["sonar"];
  ASSERT_TRUE(sonar.is_object()) << g_run->summary.dump();
  const double lost = sonar["lost_fraction"].get<double>();
  std::cout << "simulated head: " << sonar.dump() << "\n";
  EXPECT_GT(sonar["pings_sent"].get<std::uint64_t>(), 1000u);
  EXPECT_LE(lost, kMaxLostPings) << "the simulated head lost "
                                 << sonar["pings_lost"].get<std::int64_t>() << " of "
                                 << sonar["pings_commanded"].get<std::int64_t>()
                                 << " pings commanded (" << 100 * lost
                                 << " %): its echo model (render "
                                 << sonar["render_mean_ms"].get<double>()
                                 << " ms a ping) cannot keep up with speed " << speed()
                                 << " on this machine; " << sonar.dump();
}

TEST_F(SurveyE2e, CavemapMapRebuildsTheDaemonsMapFromItsLogs) {
  const std::vector<fs::path> logs = log_files(out() / "logs");
  ASSERT_FALSE(logs.empty());
  const fs::path offline = out() / "offline.cvm";
  std::vector<std::string> argv{(test::bin_dir() / "cavemap").string(), "map"};
  for (const auto& l : logs) argv.push_back(l.string());
  // The daemon's map configuration (the same for both runs): resolution, beam model, anchor.
  argv.insert(argv.end(),
              {"--config", (out() / "cavemapd-1.json").string(), "-o", offline.string()});
  auto child = sim::ChildProcess::spawn(argv, {}, out() / "map.out");
  ASSERT_TRUE(child) << child.error();
  const auto rc = child->wait_for(120s);
  ASSERT_TRUE(rc);
  ASSERT_EQ(*rc, 0) << test::read_file(out() / "map.out");

  test::expect_same_map(test::read_map(out() / "state" / "map.cvm"), test::read_map(offline));
}

namespace {

// The EPSG code gdalinfo reports for a raster's CRS (its WKT's last ID).
int epsg_of(const nlohmann::json& info) {
  const std::string wkt = info["coordinateSystem"]["wkt"].get<std::string>();
  const auto at = wkt.rfind("ID[\"EPSG\",");
  return at == std::string::npos ? 0 : std::stoi(wkt.substr(at + 10));
}

}  // namespace

TEST_F(SurveyE2e, GeoreferencedExportsPutTheWallsAndTheTrackWhereTheWorldHasThem) {
  CAVEMAP_REQUIRE_TOOL(test::georef::kGdalinfo, "gdal-bin");
  namespace gr = test::georef;
  auto truth_file = sw::read_truth(out() / "truth.json");
  ASSERT_TRUE(truth_file) << truth_file.error();
  const sw::GeoPoint a = truth_file->world->anchor();
  const GeographicLib::LocalCartesian world_frame(a.lat_deg, a.lon_deg, a.height_m);
  const auto map_file = out() / "state" / "map.cvm";
  auto map = mapping::load_map<mapping::OctreeMap::kBrickLog2>(map_file);
  ASSERT_TRUE(map) << map.error();
  const double res = map->resolution();

  // A known wall point: the true wall sample with the most occupied cells within one cell.
  const sw::TruthSurface truth = sw::truth_of(*truth_file->world, res);
  mapping::Vec3 wall;
  int best = 0;
  for (const auto& sample : truth.samples) {
    const auto k = mapping::cell_of(sample.point, res);
    int n = 0;
    for (int dx = -1; dx <= 1; ++dx)
      for (int dy = -1; dy <= 1; ++dy)
        for (int dz = -1; dz <= 1; ++dz) {
          const mapping::CellKey c{k->x + dx, k->y + dy, k->z + dz};
          const mapping::Vec3 p = mapping::center_of(c, res);
          n += map->probability(c) > 0.5 &&
               std::hypot(p.x - sample.point.x, p.y - sample.point.y, p.z - sample.point.z) <= res;
        }
    if (n > best) {
      best = n;
      wall = sample.point;
    }
  }
  ASSERT_GT(best, 0) << "the map found no wall";
  double lat = 0, lon = 0, h = 0;
  world_frame.Reverse(wall.x, wall.y, wall.z, lat, lon, h);

  const auto dir = out() / "georef";
  fs::create_directories(dir);
  const auto tif = dir / "plan.tif";
  test::run_cavemap({"export", "--map", map_file.string(), "-o", tif.string()}, dir / "plan.out");
  auto info = gr::run_tool({gr::kGdalinfo, "-json", tif.string()}, dir / "gdalinfo.out");
  ASSERT_TRUE(info);
  const int epsg = epsg_of(nlohmann::json::parse(*info));
  ASSERT_GT(epsg, 32600) << *info;
  const auto utm = gr::proj_utm(lon, lat, epsg, dir);
  ASSERT_TRUE(utm);
  bool found = false;
  const auto around = gr::raster_values(tif, gr::neighbourhood(*utm, res), 3, dir);
  ASSERT_EQ(around.size(), 9u);
  for (const auto& v : around) found |= v[2] > 0;
  EXPECT_TRUE(found) << "no occupied column within a cell of the wall at " << wall.x << " "
                     << wall.y << " " << wall.z;

  if (std::filesystem::exists(gr::kCloudCompare) || std::getenv("CI") != nullptr) {
    const auto ply = dir / "map.ply";
    test::run_cavemap({"export", "--map", map_file.string(), "-o", ply.string(), "--crs", "utm"},
                      dir / "ply.out");
    const auto shift = gr::ply_global_shift(ply);
    ASSERT_TRUE(shift);
    const auto pts = gr::cloudcompare_points(ply, *shift, dir);
    ASSERT_FALSE(pts.empty()) << test::read_file(dir / "cloudcompare.out");
    const double height_msl = wall.z;  // the world's z is up from mean sea level
    double nearest = std::numeric_limits<double>::infinity();
    for (const auto& q : pts) {
      nearest = std::min(nearest,
                         std::hypot(q[0] - utm->easting, q[1] - utm->northing, q[2] - height_msl));
    }
    EXPECT_LE(nearest, res) << "CloudCompare's nearest point to the wall";
  }

  // The track: /pose of both logs, as GeoJSON, against the simulator's truth (1 Hz of survey
  // time, straight lines in between).
  std::vector<std::string> args{"track"};
  for (const auto& l : log_files(out() / "logs")) args.push_back(l.string());
  const auto track = dir / "track.geojson";
  args.insert(args.end(), {"-o", track.string()});
  test::run_cavemap(args, dir / "track.out");
  EXPECT_EQ(gr::ogr_feature_count(track, std::nullopt, dir), 1);
  const auto geo = nlohmann::json::parse(test::read_file(track));
  const auto truth_json = nlohmann::json::parse(test::read_file(out() / "truth.json"));
  std::vector<mapping::Vec3> truth_track;
  for (const auto& row : truth_json["track"]) {
    truth_track.push_back({row[1].get<double>(), row[2].get<double>(), row[3].get<double>()});
  }
  const auto distance_to_truth = [&](mapping::Vec3 p) {
    double d = std::numeric_limits<double>::infinity();
    for (std::size_t i = 0; i + 1 < truth_track.size(); ++i) {
      const mapping::Vec3 s0 = truth_track[i], s1 = truth_track[i + 1];
      const mapping::Vec3 u{s1.x - s0.x, s1.y - s0.y, s1.z - s0.z};
      const double uu = u.x * u.x + u.y * u.y + u.z * u.z;
      double t = uu > 0 ? ((p.x - s0.x) * u.x + (p.y - s0.y) * u.y + (p.z - s0.z) * u.z) / uu : 0;
      t = std::clamp(t, 0.0, 1.0);
      d = std::min(d, std::hypot(p.x - s0.x - t * u.x, p.y - s0.y - t * u.y, p.z - s0.z - t * u.z));
    }
    return d;
  };
  const auto& g = geo["features"][0]["geometry"];
  std::vector<nlohmann::json> lines;
  if (g["type"] == "LineString") lines.push_back(g["coordinates"]);
  for (const auto& l : g.value("coordinates", nlohmann::json::array())) {
    if (g["type"] == "MultiLineString") lines.push_back(l);
  }
  std::size_t points = 0;
  double worst = 0;
  for (const auto& line : lines) {
    for (const auto& c : line) {
      double x = 0, y = 0, z = 0;
      // RFC 7946: longitude, latitude, ellipsoidal height.
      world_frame.Forward(c[1].get<double>(), c[0].get<double>(), c[2].get<double>(), x, y, z);
      worst = std::max(worst, distance_to_truth({x, y, z}));
      ++points;
    }
  }
  std::printf("track: %zu points, farthest %.3f m from the true track\n", points, worst);
  EXPECT_GT(points, 100u);
  // The pool's position error (GPS 2 cm, tether 5 cm + 0.5 %, depth) plus the lever of a
  // wobble-free ROV: half a metre is several sigma.
  EXPECT_LT(worst, 0.5);
}
