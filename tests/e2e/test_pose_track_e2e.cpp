// The daemon's pose against the simulator's true trajectory, per survey phase.
//
// The first two stations of the short pool survey (`cavemap sim --world pool --survey short`:
// surface, descent, transit, landing, settling, a scan, lift-off, transit, landing, settling,
// a scan) are played at kSpeed times real time through the four simulated devices into a real
// cavemapd on the configuration `cavemap sim --config-out` writes. The test watches the daemon's
// `pose` stream (the state the pose estimator gave each placed ray, at the ping's time) and
// compares each with the survey's truth at that time: horizontal and vertical position error
// and heading error, RMS and maximum per phase.
//
// The bounds come from the pool's error model (docs/worlds.md, "Device errors";
// sim::world::device_errors):
//  - still phases (surface, settle, scan: the ROV is parked on the bottom or at the boat): the
//    tether's error, sigma_t = base + per_m x distance per axis, and the base GPS's sigma_g, give
//    a horizontal error of sigma_h = sqrt(2 (sigma_t^2 + sigma_g^2)); RMS within 3 sigma_h and
//    every sample within 5 sigma_h. Depth is the Pro III's 10-bit count (one count 0.102 m of
//    fresh water): within half a count. Heading is whole degrees: within 1 degree.
//  - moving phases add what the time stamps cost: every sample is stamped on arrival, so the
//    tether's fix is late by its time on the 4800-baud line (a 45-byte $PKCFR: 94 ms), plus the
//    scheduling of two processes on a loaded machine; at kSpeed that is kSpeed times as much
//    survey time, times the fastest the truth moved in that phase (docs/pose.md, "Time": the
//    sigma model does not include latency).
// The run is deterministic for its seed except for that scheduling, which only the moving
// phases' allowance absorbs.

#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <map>
#include <thread>
#include <vector>

#include <fmt/format.h>

#include "cavemap/sim/world/survey.hpp"
#include "cavemap/sim/world/survey_run.hpp"
#include "daemon_process.hpp"
#include "survey_daemon.hpp"
#include "test_support.hpp"

using namespace cavemap;
namespace sw = sim::world;
using namespace std::chrono_literals;

namespace {

constexpr double kSpeed = 8.0;
// The tether's fix on the line: 45 bytes of $PKCFR at 4800 baud, 10 bits a byte.
constexpr double kTetherLineS = 45.0 * 10.0 / 4800.0;
// Real seconds of scheduling two processes may add to a sample's time stamp: typical (for RMS)
// and worst (for the maximum) on a loaded two-core machine.
constexpr double kSchedulingTypicalS = 0.05;
constexpr double kSchedulingWorstS = 0.3;
// Whole-degree headings and the 10-bit depth count (10.05 mbar a count, fresh water).
constexpr double kHeadingQuantumDeg = 1.0;
constexpr double kDepthCountM = 10.05 * 100.0 / (1000.0 * 9.80665);

bool still(sw::SurveyPhase p) {
  return p == sw::SurveyPhase::surface || p == sw::SurveyPhase::settle ||
         p == sw::SurveyPhase::scan;
}

double heading_difference(double a, double b) {
  double d = std::fmod(a - b, 360.0);
  if (d > 180.0) d -= 360.0;
  if (d < -180.0) d += 360.0;
  return std::abs(d);
}

struct Errors {
  std::vector<double> horizontal, vertical, heading;
  double sigma_h = 0.0;             // the error model's, largest over the phase's samples
  double max_speed_mps = 0.0;       // the truth's, over the phase
  double max_turn_dps = 0.0;        // likewise
  std::size_t within_reported = 0;  // samples whose horizontal error is within 3 x sigma_m
};

double rms(const std::vector<double>& v) {
  double s = 0.0;
  for (const double x : v) s += x * x;
  return v.empty() ? 0.0 : std::sqrt(s / static_cast<double>(v.size()));
}
double max_of(const std::vector<double>& v) {
  return v.empty() ? 0.0 : *std::max_element(v.begin(), v.end());
}

}  // namespace

TEST(PoseTrackE2e, TheDaemonsPoseFollowsTheTrueTrackWithinTheErrorModel) {
  test::SurveyDaemon sd;
  sw::SurveyRunOptions o;
  o.world = "pool";
  o.survey = "short";
  o.speed = kSpeed;
  o.seed = 1;
  ASSERT_EQ(sd.set_up(o), "");
  test::DaemonProcess& d = sd.daemon;
  const sw::Survey& survey = sd.survey();
  const double end_s = sd.end_s;
  auto client = d.connect();
  ASSERT_TRUE(client) << d.output();
  ASSERT_TRUE(client->request({{"cmd", "watch"}, {"streams", {{"pose", 10}}}}, "WATCH"));
  sd.play();

  std::map<sw::SurveyPhase, Errors> by_phase;
  std::size_t events = 0;
  const auto deadline =
      std::chrono::steady_clock::now() + std::chrono::duration<double>(end_s / kSpeed + 60.0);
  double last_t = 0.0;
  const sw::DeviceErrors model = sw::device_errors(o);
  while (last_t < end_s && std::chrono::steady_clock::now() < deadline) {
    auto e = client->read_json(2s);
    if (!e || e->value("class", "") != "POSE") continue;
    const nlohmann::json& state = (*e)["state"];
    if (!state.value("known", false)) continue;
    ++events;
    const double t = sd.survey_time((*e)["time"].get<double>());
    last_t = t;
    if (t < 0.0 || t >= end_s) continue;
    const sw::SurveyState truth = survey.at(t);
    Errors& err = by_phase[truth.phase];
    const double dx = state["x"].get<double>() - truth.rov.position.x;
    const double dy = state["y"].get<double>() - truth.rov.position.y;
    const double h = std::hypot(dx, dy);
    err.horizontal.push_back(h);
    err.vertical.push_back(std::abs(state["z"].get<double>() - truth.rov.position.z));
    err.heading.push_back(
        heading_difference(state["heading_deg"].get<double>(), truth.rov.heading_deg));
    const double distance =
        std::hypot(truth.rov.position.x - truth.boat.x, truth.rov.position.y - truth.boat.y,
                   truth.rov.position.z - truth.boat.z);
    const double sigma_t = model.tether_base_m + model.tether_per_m * distance;
    err.sigma_h = std::max(
        err.sigma_h,
        std::sqrt(2.0 * (sigma_t * sigma_t + model.gps_drift_sigma_m * model.gps_drift_sigma_m)));
    if (h <= 3.0 * state["sigma_m"].get<double>()) ++err.within_reported;
  }
  sd.stop_devices();
  // How fast the daemon stops is not this test's subject (test_viewer_e2e and the reliability
  // tests hold it to a second): under ASan the map worker, unoptimised, can still be
  // integrating a few seconds of queued rays when SIGTERM comes, and it saves them all.
  EXPECT_EQ(d.stop(std::chrono::seconds(60)), std::optional<int>(0)) << d.output();
  ASSERT_GE(last_t, end_s) << "the pose stream stopped at survey time " << last_t << " of " << end_s
                           << " (" << events << " events)\n"
                           << d.output();

  // The truth's fastest motion in each phase, sampled every 0.1 survey seconds.
  for (double t = 0.0; t < end_s; t += 0.1) {
    const sw::SurveyState a = survey.at(t), b = survey.at(t + 0.1);
    const auto it = by_phase.find(a.phase);
    if (it == by_phase.end()) continue;
    const double speed = std::hypot(a.velocity.x, a.velocity.y, a.velocity.z);
    it->second.max_speed_mps = std::max(it->second.max_speed_mps, speed);
    it->second.max_turn_dps = std::max(
        it->second.max_turn_dps, heading_difference(b.rov.heading_deg, a.rov.heading_deg) / 0.1);
  }

  for (const sw::SurveyPhase p :
       {sw::SurveyPhase::descend, sw::SurveyPhase::transit, sw::SurveyPhase::scan}) {
    EXPECT_GE(by_phase[p].horizontal.size(), 5u) << "too few samples in " << sw::to_string(p);
  }
  for (const auto& [phase, err] : by_phase) {
    const std::size_t n = err.horizontal.size();
    // The survey-time lag of a sample stamped late by `real_s`, times how fast the truth moved.
    const auto lag = [&](double real_s, double rate) { return rate * kSpeed * real_s; };
    const double typical_s = kTetherLineS + kSchedulingTypicalS;
    const double worst_s = kTetherLineS + kSchedulingWorstS;
    const bool moving = !still(phase);
    const double h_rms = 3.0 * err.sigma_h + (moving ? lag(typical_s, err.max_speed_mps) : 0.0);
    const double h_max = 5.0 * err.sigma_h + (moving ? lag(worst_s, err.max_speed_mps) : 0.0);
    const double v_max =
        kDepthCountM / 2.0 + 0.01 + (moving ? lag(worst_s, err.max_speed_mps) : 0.0);
    const double v_rms =
        kDepthCountM / 2.0 + 0.01 + (moving ? lag(typical_s, err.max_speed_mps) : 0.0);
    const double a_max = kHeadingQuantumDeg + (moving ? lag(worst_s, err.max_turn_dps) : 0.0);
    const double a_rms = kHeadingQuantumDeg + (moving ? lag(typical_s, err.max_turn_dps) : 0.0);
    const std::string line = fmt::format(
        "{:>8}: {:3} samples; horizontal RMS {:.3f} max {:.3f} m (bounds {:.3f}, {:.3f}); "
        "vertical RMS {:.3f} max {:.3f} m ({:.3f}, {:.3f}); heading RMS {:.2f} max {:.2f} deg "
        "({:.2f}, {:.2f}); {} of {} within 3 x the reported sigma",
        sw::to_string(phase), n, rms(err.horizontal), max_of(err.horizontal), h_rms, h_max,
        rms(err.vertical), max_of(err.vertical), v_rms, v_max, rms(err.heading),
        max_of(err.heading), a_rms, a_max, err.within_reported, n);
    std::printf("%s\n", line.c_str());
    if (n < 3) continue;  // a phase of a few pings (a short landing): printed, not judged
    EXPECT_LE(rms(err.horizontal), h_rms) << line;
    EXPECT_LE(max_of(err.horizontal), h_max) << line;
    EXPECT_LE(rms(err.vertical), v_rms) << line;
    EXPECT_LE(max_of(err.vertical), v_max) << line;
    EXPECT_LE(rms(err.heading), a_rms) << line;
    EXPECT_LE(max_of(err.heading), a_max) << line;
    // The estimator's sigma is honest where the ROV is still (docs/pose.md: an honest sigma
    // matters as much as the position): nine in ten samples within three of them.
    if (!moving) {
      EXPECT_GE(err.within_reported * 10, n * 9) << line;
    }
  }
}
