#include "cavemap/sim/world/survey_run.hpp"

#include <algorithm>
#include <boost/asio/executor_work_guard.hpp>
#include <cmath>
#include <fstream>
#include <utility>

#include <fmt/format.h>

#include "cavemap/mapping/localise/localise_config.hpp"
#include "cavemap/sim/gps_receiver.hpp"
#include "cavemap/sim/rov/videoray_pro3_sim.hpp"
#include "cavemap/sim/seanet_head.hpp"
#include "cavemap/sim/smart_tether.hpp"
#include "cavemap/sim/world/cave_world.hpp"
#include "cavemap/sim/world/echo_model.hpp"
#include "cavemap/sim/world/pool_world.hpp"
#include "cavemap/sim/world/survey_devices.hpp"
#include "cavemap/sim/world/world_sonar.hpp"

namespace cavemap::sim::world {
namespace {

using namespace std::chrono_literals;

// The sonar setup the generated configuration asks for, per world. 30 m covers the pool's
// width and the cave's depth and width from any station (its length is covered station by
// station); 0.1 m bins match the map's 0.1 m cells; 1.8 degree steps are the thesis's
// (worlds.md: a 32 s scan is two turns at 12.8 pings/s).
constexpr double kSonarRangeM = 30.0;
constexpr double kSonarResolutionM = 0.1;
constexpr double kSonarStepDeg = 1.8;
constexpr double kNearFieldCutM = 3.0;
// How often the GPS's fix is switched on and off by the survey's dropout windows (real time).
constexpr auto kGpsWatchPeriod = 100ms;

nlohmann::json mounting_json(const protocol::SonarMounting& m) {
  return {{"orientation", protocol::to_string(m.orientation)},
          {"inverted", m.inverted},
          {"offset_forward_m", m.offset_forward_m},
          {"offset_starboard_m", m.offset_starboard_m},
          {"offset_down_m", m.offset_down_m},
          {"bearing_offset_deg", m.bearing_offset_deg}};
}

bool is_pool(const SurveyRunOptions& o) {
  return o.world == "pool";
}

}  // namespace

DeviceErrors device_errors(const SurveyRunOptions& options) {
  DeviceErrors e;
  if (is_pool(options)) {
    // The pool's base stands on the deck at a surveyed point (worlds.md: no drift, no dropouts),
    // and the thesis's pool tether data were "mock": a few centimetres, growing with distance
    // (0.1 m at 10 m, the survey model's constant 0.1 m).
    e.gps_drift_sigma_m = 0.02;
    e.tether_base_m = 0.05;
    e.tether_per_m = 0.005;
    e.water_density = protocol::videoray::kFreshWaterDensity;
  } else {
    // A consumer receiver on a drifting boat, and KCF's figures: 0.3 m + 2 % of the distance
    // (smart_tether.hpp: about 1.5 m at 60 m of tether).
    e.gps_drift_sigma_m = 1.5;
    e.tether_base_m = 0.3;
    e.tether_per_m = 0.02;
    e.water_density = protocol::videoray::kSeaWaterDensity;
  }
  const double k = std::max(0.0, options.position_noise);
  e.gps_drift_sigma_m *= k;
  e.tether_base_m *= k;
  e.tether_per_m *= k;
  return e;
}

tl::expected<std::shared_ptr<const World>, std::string> make_world(std::string_view name,
                                                                   std::uint64_t seed) {
  if (name == "pool") return std::make_shared<const PoolWorld>();
  if (name == "cave") {
    CaveOptions o;
    o.seed = seed;
    return std::make_shared<const CaveWorld>(o);
  }
  return tl::unexpected(fmt::format("no world \"{}\" (pool or cave)", name));
}

tl::expected<std::shared_ptr<const Survey>, std::string> make_survey(const World& world,
                                                                     std::string_view name,
                                                                     std::uint64_t seed) {
  auto survey = named_survey(world, name, seed);
  if (!survey) {
    std::string names;
    for (const auto& n : survey_names(world)) names += (names.empty() ? "" : ", ") + n;
    return tl::unexpected(
        fmt::format("no survey \"{}\" in the {} (one of: {})", name, world.name(), names));
  }
  return std::make_shared<const Survey>(std::move(*survey));
}

std::vector<MountingSpan> mounting_spans(const Survey& survey) {
  // Legs are not public; the survey is sampled finely enough to find every remount (they last
  // tens of seconds) and the edge is then found by bisection.
  std::vector<MountingSpan> spans;
  const double end = survey.duration_s();
  constexpr double kStep = 0.5;
  MountingSpan current{0.0, end, survey.at(0.0).mounting};
  for (double t = kStep; t < end + kStep; t += kStep) {
    const double tt = std::min(t, end);
    const protocol::SonarMounting m = survey.at(tt).mounting;
    if (m == current.mounting) continue;
    double lo = tt - kStep, hi = tt;
    while (hi - lo > 1e-3) {
      const double mid = 0.5 * (lo + hi);
      (survey.at(mid).mounting == current.mounting ? lo : hi) = mid;
    }
    current.end_s = hi;
    spans.push_back(current);
    current = MountingSpan{hi, end, m};
  }
  spans.push_back(current);
  return spans;
}

nlohmann::json daemon_config(const SurveyRunOptions& o, const World& world,
                             const protocol::SonarMounting& mounting) {
  // Rate limits (a move faster than this is a jump, sigma grows at this rate) are scaled by the
  // speed, within each key's documented range (docs/config.md).
  const double n = std::max(o.speed, 1e-3);
  const DeviceErrors e = device_errors(o);
  const double k = std::clamp(o.config_sigma_scale, 0.01, 100.0);
  const GeoPoint anchor = world.anchor();
  const auto dev = [&](std::string_view role) { return (o.pty_dir / role).string(); };
  nlohmann::json c;
  c["log_level"] = "info";
  c["devices"]["sonar"] = {{"driver", "seanet"},
                           {"path", dev("sonar")},
                           {"baud", 115200},
                           {"range_m", kSonarRangeM},
                           {"resolution_m", kSonarResolutionM},
                           {"step_deg", kSonarStepDeg},
                           {"continuous", true},
                           {"mounting", mounting_json(mounting)},
                           {"reopen_max_ms", 500}};
  c["devices"]["rov"] = {{"driver", "videoray-pro3"},
                         {"path", dev("rov")},
                         {"baud", 9600},
                         {"water", e.water_density},
                         {"declination_deg", 0.0},
                         {"max_depth_rate_mps", std::min(2.0 * n, 100.0)},
                         {"max_turn_rate_dps", std::min(180.0 * n, 3600.0)},
                         {"reopen_max_ms", 500}};
  c["devices"]["tether"] = {{"driver", "kcf-tether"},
                            {"path", dev("tether")},
                            {"baud", 4800},
                            {"hunt_baud", false},
                            {"mode", o.tether == TetherMode::relative ? "relative" : "absolute"},
                            {"reopen_max_ms", 500}};
  c["devices"]["gps"] = {{"driver", "nmea-gps"},
                         {"path", dev("gps")},
                         {"baud", 9600},
                         {"hunt_baud", false},
                         {"reopen_max_ms", 500}};
  c["pose"] = {
      {"anchor",
       {{"lat_deg", anchor.lat_deg}, {"lon_deg", anchor.lon_deg}, {"height_m", anchor.height_m}}},
      {"declination_deg", 0.0},
      {"boat",
       {{"gps_sigma_m", std::max(k * e.gps_drift_sigma_m, 0.01)},
        {"drift_mps", std::min(0.2 * n, 50.0)},
        {"max_speed_mps", std::min(10.0 * n, 100.0)},
        {"turn_rate_dps", std::min(2.0 * n, 360.0)}}},
      {"tether",
       {{"mode", o.tether == TetherMode::relative ? "relative" : "absolute"},
        {"sigma_m", std::max(k * e.tether_base_m, 0.01)},
        {"sigma_per_m", k * e.tether_per_m},
        {"rov_speed_mps", std::min(1.5 * n, 50.0)}}},
      {"rov",
       {{"vertical_speed_mps", std::min(1.0 * n, 50.0)},
        {"turn_rate_dps", std::min(30.0 * n, 3600.0)}}}};
  // The map carries the same anchor (so `cavemap map --config` of this file rebuilds it with
  // the same parameters), and ignores the simulated head's near field: the echo model's
  // near-field noise (55 dB falling 14.5 dB/m, log-normal, docs/worlds.md after the thesis's
  // Figure 20) crosses the beam model's 90-count "strong return" out to about 3 m, and a first
  // "hit" there stops all free-space evidence for the rest of the ping (docs/accuracy.md).
  c["map"] = {
      {"resolution_m", 0.1},
      {"anchor",
       {{"lat_deg", anchor.lat_deg}, {"lon_deg", anchor.lon_deg}, {"height_m", anchor.height_m}}},
      {"beam", {{"min_range_m", kNearFieldCutM}}}};
  // The localisation's prior follows the estimator's errors in the daemon's (wall-clock) time: at
  // n times real time they change n times faster, so its correlation times are divided by n, as
  // the rates above are multiplied (docs/localisation.md, "Live, in cavemapd"). Without this a
  // live demo at 6x ran the filter as if its errors were six times slower than they are.
  const mapping::localise::LocaliseConfig localise;
  const auto scaled = [n](double seconds) { return std::max(seconds / n, 0.01); };
  c["localise"] = {{"horizontal_tau_s", scaled(localise.horizontal_tau_s)},
                   {"vertical_tau_s", scaled(localise.vertical_tau_s)},
                   {"heading_tau_s", scaled(localise.heading_tau_s)},
                   {"scan_match",
                    {{"correction_smoothing_s", scaled(localise.scan_match.correction_smoothing_s)},
                     {"max_gap_s", scaled(localise.scan_match.max_gap_s)}}}};
  return c;
}

SurveyRun::SurveyRun(boost::asio::io_context& io, SurveyRunOptions options,
                     std::shared_ptr<const World> world, std::shared_ptr<const Survey> survey)
    : io_(io),
      options_(std::move(options)),
      world_(std::move(world)),
      survey_(std::move(survey)),
      gps_timer_(io) {}

SurveyRun::~SurveyRun() {
  stop();
  stop_head();
}

void SurveyRun::stop_head() {
  if (!head_thread_.joinable()) return;
  head_io_.stop();
  head_thread_.join();
}

tl::expected<std::unique_ptr<SurveyRun>, std::string> SurveyRun::create(boost::asio::io_context& io,
                                                                        SurveyRunOptions o) {
  if (!(o.speed > 0.0) || o.speed > 1000.0) {
    return tl::unexpected(fmt::format("speed {} is not in (0, 1000]", o.speed));
  }
  if (!(o.echo_noise >= 0.0) || !(o.position_noise >= 0.0)) {
    return tl::unexpected(std::string("noise levels must be zero or more"));
  }
  auto world = make_world(o.world, o.seed);
  if (!world) return tl::unexpected(world.error());
  auto survey = make_survey(**world, o.survey, o.seed);
  if (!survey) return tl::unexpected(survey.error());
  std::error_code ec;
  std::filesystem::create_directories(o.pty_dir, ec);
  if (ec) return tl::unexpected(fmt::format("{}: {}", o.pty_dir.string(), ec.message()));

  auto run = std::make_unique<SurveyRun>(io, o, *world, *survey);
  SurveyRun& r = *run;
  const DeviceErrors e = device_errors(o);
  const double n = o.speed;
  const std::shared_ptr<const Survey> s = r.survey_;
  // Every trajectory reads the survey at speed x the device's own time since start().
  const auto scaled = [n](auto f) { return [f = std::move(f), n](double t) { return f(t * n); }; };

  // The sonar head: the world as its scene, its pose from the survey at the ping's time.
  EchoOptions echo;
  echo.noise_level = o.echo_noise;
  echo.seed = o.seed;
  auto start_ns = std::make_shared<std::atomic<std::int64_t>>(0);
  HeadPoseSource pose = [s, start_ns, n](std::int64_t time_ns) {
    return s->head_at(n * static_cast<double>(time_ns - start_ns->load()) * 1e-9);
  };
  SeanetHeadOptions head;
  head.link = r.device_path("sonar");
  head.baud = static_cast<unsigned>(std::min(115200.0 * n, 4.0e6));
  head.time_scale = n;
  head.seed = o.seed;
  head.scene = std::make_shared<WorldScene>(WorldSonarView(r.world_, EchoModel(echo), pose));
  auto h = SeanetHead::create(r.head_io_, head);
  if (!h) return tl::unexpected(fmt::format("sonar pty: {}", h.error().message()));
  r.head_ = std::move(*h);
  r.start_ns_holder_ = start_ns;
  // The head boots now, while the host connects; its loop never runs out of work before stop().
  r.head_thread_ = std::thread([&r] {
    auto guard = boost::asio::make_work_guard(r.head_io_);
    r.head_io_.run();
  });

  // The ROV: depth and heading (true = magnetic: the run's declination is 0) from the survey.
  rov::VideoRayPro3Sim::Options ro;
  ro.pty.link = r.device_path("rov");
  ro.calibration.water_density = e.water_density;
  ro.faults.seed = o.seed;
  auto rv = rov::VideoRayPro3Sim::create(io, ro, scaled([s](double t) {
                                           const SurveyState st = s->at(t);
                                           rov::RovTruth state;
                                           state.depth_m = st.depth_m;
                                           state.heading_deg = st.rov.heading_deg;
                                           state.pitch_deg = st.rov.pitch_deg;
                                           state.roll_deg = st.rov.roll_deg;
                                           return state;
                                         }));
  if (!rv) return tl::unexpected(fmt::format("rov pty: {}", rv.error().message()));
  r.rov_ = std::move(*rv);

  const BoatTrajectory boat = scaled(boat_trajectory(s, r.world_->anchor()));
  const RovTrajectory rov_offset = scaled(rov_trajectory(s));

  SmartTetherOptions to;
  to.mode = o.tether == TetherMode::relative ? SmartTetherOptions::Mode::relative
                                             : SmartTetherOptions::Mode::absolute;
  to.link = r.device_path("tether");
  to.base_error_m = e.tether_base_m;
  to.error_per_metre = e.tether_per_m;
  to.error_tau_s = kTetherTauS / n;
  to.seed = o.seed * 2 + 1;
  auto t = SimSmartTether::create(io, to, boat, rov_offset);
  if (!t) return tl::unexpected(fmt::format("tether pty: {}", t.error().message()));
  r.tether_ = std::move(*t);

  GpsReceiverOptions go;
  go.link = r.device_path("gps");
  go.drift_sigma_m = e.gps_drift_sigma_m;
  go.drift_tau_s = kGpsTauS / n;
  go.seed = o.seed * 2;
  auto g = SimGpsReceiver::create(io, go, boat);
  if (!g) return tl::unexpected(fmt::format("gps pty: {}", g.error().message()));
  r.gps_ = std::move(*g);
  return run;
}

void SurveyRun::start() {
  start_ = std::chrono::steady_clock::now();
  start_ns_ =
      std::chrono::duration_cast<std::chrono::nanoseconds>(start_.time_since_epoch()).count();
  start_ns_holder_->store(start_ns_);
  started_ = true;
  rov_->start();
  tether_->start();
  gps_fix_ = survey_->gps_valid(0.0);
  gps_->set_fix(gps_fix_);
  gps_->start();
  watch_gps();
}

void SurveyRun::stop() {
  if (!started_) return;
  started_ = false;
  gps_timer_.cancel();
  if (rov_) rov_->stop();
  if (tether_) tether_->stop();
  if (gps_) gps_->stop();
  stop_head();
}

void SurveyRun::watch_gps() {
  gps_timer_.expires_after(kGpsWatchPeriod);
  gps_timer_.async_wait([this](boost::system::error_code ec) {
    if (ec || !started_) return;
    const bool fix = survey_->gps_valid(survey_time_s());
    if (fix != gps_fix_) {
      if (!fix) ++gps_dropouts_;
      gps_fix_ = fix;
      gps_->set_fix(fix);
    }
    watch_gps();
  });
}

double SurveyRun::survey_time_s() const {
  if (start_ns_ == 0) return 0.0;
  const double real =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
  return std::clamp(real * options_.speed, 0.0, survey_->duration_s());
}

SurveyRunStats SurveyRun::stats() const {
  SurveyRunStats s;
  if (!head_thread_.joinable()) {
    const SeanetHeadStats& h = head_->stats();
    s.pings = h.pings;
    s.pings_late = h.pings_late;
    s.late_s = h.late_s;
    s.pings_lost = h.pings_lost;
    s.render_mean_ms = h.pings > 0 ? 1e3 * h.render_s / static_cast<double>(h.pings) : 0.0;
    s.render_max_ms = 1e3 * h.render_max_s;
  }
  s.rov_replies = rov_->replies_sent();
  s.tether_sentences = tether_->sentences();
  s.gps_epochs = gps_->epochs();
  s.gps_dropouts = gps_dropouts_;
  return s;
}

nlohmann::json stats_json(const SurveyRunStats& s) {
  const double commanded = static_cast<double>(s.pings) + s.pings_lost;
  return {{"sonar",
           {{"pings_commanded", std::llround(commanded)},
            {"pings_sent", s.pings},
            {"pings_late", s.pings_late},
            {"pings_lost", std::llround(s.pings_lost)},
            {"lost_fraction", commanded > 0.0 ? s.pings_lost / commanded : 0.0},
            {"late_s", s.late_s},
            {"render_mean_ms", s.render_mean_ms},
            {"render_max_ms", s.render_max_ms}}},
          {"rov_replies", s.rov_replies},
          {"tether_sentences", s.tether_sentences},
          {"gps_epochs", s.gps_epochs},
          {"gps_dropouts", s.gps_dropouts}};
}

nlohmann::json SurveyRun::truth_json() const {
  const GeoPoint a = world_->anchor();
  nlohmann::json j;
  j["format"] = "cavemap-sim-truth";
  j["format_version"] = 1;
  j["world"] = options_.world;
  j["survey"] = options_.survey;
  j["seed"] = options_.seed;
  j["speed"] = options_.speed;
  j["echo_noise"] = options_.echo_noise;
  j["position_noise"] = options_.position_noise;
  j["tether"] = options_.tether == TetherMode::relative ? "relative" : "absolute";
  j["duration_s"] = survey_->duration_s();
  j["start_steady_ns"] = start_ns_;
  j["anchor"] = {{"lat_deg", a.lat_deg}, {"lon_deg", a.lon_deg}, {"height_m", a.height_m}};
  j["frame"] =
      "east-north-up metres at the anchor; cavemapd's pose.anchor is the same point, so map "
      "coordinates are world coordinates";
  const Aabb b = world_->truth_bounds();
  j["truth_bounds"] = {{b.lo.x, b.lo.y, b.lo.z}, {b.hi.x, b.hi.y, b.hi.z}};
  nlohmann::json stations = nlohmann::json::array();
  for (const Station& st : survey_->stations()) {
    stations.push_back({{"index", st.index},
                        {"set", st.set},
                        {"position", {st.position.x, st.position.y, st.position.z}},
                        {"heading_deg", st.heading_deg},
                        {"landed", st.landed},
                        {"mounting", mounting_json(st.mounting)},
                        {"scan_start_s", st.scan_start_s},
                        {"scan_end_s", st.scan_end_s}});
  }
  j["stations"] = std::move(stations);
  nlohmann::json spans = nlohmann::json::array();
  for (const MountingSpan& m : mounting_spans(*survey_)) {
    spans.push_back(
        {{"start_s", m.start_s}, {"end_s", m.end_s}, {"mounting", mounting_json(m.mounting)}});
  }
  j["mounting_spans"] = std::move(spans);
  // The ROV's reference point once a survey second: t, x, y, z, heading, phase, gps_valid.
  nlohmann::json track = nlohmann::json::array();
  for (double t = 0.0; t <= survey_->duration_s(); t += 1.0) {
    const SurveyState st = survey_->at(t);
    track.push_back({t, st.rov.position.x, st.rov.position.y, st.rov.position.z, st.rov.heading_deg,
                     to_string(st.phase), st.gps_valid});
  }
  j["track"] = std::move(track);
  return j;
}

tl::expected<RunTruth, std::string> read_truth(const std::filesystem::path& file) {
  std::ifstream in(file);
  if (!in) return tl::unexpected(fmt::format("{}: cannot open", file.string()));
  const nlohmann::json j = nlohmann::json::parse(in, nullptr, false);
  if (j.is_discarded() || !j.is_object() || j.value("format", "") != "cavemap-sim-truth") {
    return tl::unexpected(fmt::format("{}: not a cavemap sim truth file", file.string()));
  }
  RunTruth t;
  try {
    t.options.world = j.at("world").get<std::string>();
    t.options.survey = j.at("survey").get<std::string>();
    t.options.seed = j.at("seed").get<std::uint64_t>();
    t.options.speed = j.at("speed").get<double>();
    t.options.echo_noise = j.at("echo_noise").get<double>();
    t.options.position_noise = j.at("position_noise").get<double>();
    t.options.tether = j.at("tether").get<std::string>() == "absolute" ? TetherMode::absolute
                                                                       : TetherMode::relative;
    t.duration_s = j.at("duration_s").get<double>();
  } catch (const nlohmann::json::exception& e) {
    return tl::unexpected(fmt::format("{}: {}", file.string(), e.what()));
  }
  auto world = make_world(t.options.world, t.options.seed);
  if (!world) return tl::unexpected(fmt::format("{}: {}", file.string(), world.error()));
  t.world = *world;
  return t;
}

}  // namespace cavemap::sim::world
