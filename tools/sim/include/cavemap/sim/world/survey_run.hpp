#pragma once
// One survey played through all four simulated devices at once (`cavemap sim`, `cavemap demo`,
// the end-to-end tests): the SeaNet head with the world as its scene and the survey's head pose,
// the VideoRay Pro III (depth and heading), the KCF Smart Tether (relative or absolute) and the
// boat's GPS (drift, dropouts), each on a pseudo-terminal symlinked in one folder (sonar, rov,
// tether, gps), all from the same trajectory, at `speed` times real time.
//
// The head renders its pings (the echo model: milliseconds each in the cave) on a thread of its
// own, so that a slow render never delays the other devices' bytes.
//
// At speed N everything moves N times faster in the eyes of a real-time host: the survey time is
// N × the time since start(); the head pings N times as often (SeanetHeadOptions::time_scale)
// so that each scan still sees its turns; the tether's and GPS's error correlation times are
// divided by N. The devices' own rates (GPS 1 Hz, tether 5 Hz, ROV 20 Hz) stay real-time rates:
// they are what the host's timeouts expect. daemon_config() scales the host's rate limits and
// the localisation's correlation times to match.
//
// The truth (`truth_json`, `cavemap sim --truth FILE`) is what the accuracy measure needs to
// rebuild the world (its name and seed), plus the run's parameters and the ROV's trajectory.

#include <atomic>
#include <chrono>
#include <cstdint>
#include <filesystem>
#include <memory>
#include <string>
#include <string_view>
#include <thread>
#include <vector>

#include <boost/asio/io_context.hpp>
#include <boost/asio/steady_timer.hpp>
#include <nlohmann/json.hpp>
#include <tl/expected.hpp>

#include "cavemap/protocol/records/sonar.hpp"
#include "cavemap/sim/world/survey.hpp"
#include "cavemap/sim/world/world.hpp"

namespace cavemap::sim {
class SeanetHead;
class SimGpsReceiver;
class SimSmartTether;
namespace rov {
class VideoRayPro3Sim;
}
}  // namespace cavemap::sim

namespace cavemap::sim::world {

enum class TetherMode : std::uint8_t { relative, absolute };

struct SurveyRunOptions {
  std::string world = "pool";  // pool or cave
  std::string survey = "short";
  std::filesystem::path pty_dir;  // sonar, rov, tether and gps appear here
  double speed = 1.0;             // survey seconds per real second
  std::uint64_t seed = 1;         // the world's detail, the survey's motion, every device's noise
  double echo_noise = 1.0;        // EchoOptions::noise_level (0: clean returns)
  double position_noise = 1.0;    // scales the GPS's and the tether's errors (0: exact)
  // The daemon configuration's σ of the GPS and the tether are the simulated errors times this:
  // 1 is a configuration that knows its devices; 0.5 and 2 are mis-set ones (docs/accuracy.md).
  double config_sigma_scale = 1.0;
  TetherMode tether = TetherMode::relative;
};

// The device errors a run uses, before position_noise scales them (docs/accuracy.md says why).
struct DeviceErrors {
  double gps_drift_sigma_m = 1.5;  // 1-sigma horizontal wander of the boat's fix
  double tether_base_m = 0.3;      // 1-sigma per axis: a floor ...
  double tether_per_m = 0.02;      // ... plus this share of the distance from the boat
  double water_density = 1025.0;   // the Pro III's depth calibration (salt or fresh)
};
[[nodiscard]] DeviceErrors device_errors(const SurveyRunOptions& options);

[[nodiscard]] tl::expected<std::shared_ptr<const World>, std::string> make_world(
    std::string_view name, std::uint64_t seed);
[[nodiscard]] tl::expected<std::shared_ptr<const Survey>, std::string> make_survey(
    const World& world, std::string_view name, std::uint64_t seed);

// A stretch of the survey with one sonar mounting. The head is remounted at the surface between
// two (the thesis's horizontal and vertical sets); the daemon runs one configuration per span.
struct MountingSpan {
  double start_s = 0.0;
  double end_s = 0.0;
  protocol::SonarMounting mounting;
};
[[nodiscard]] std::vector<MountingSpan> mounting_spans(const Survey& survey);

// A cavemapd configuration for a run: the four devices on the run's ptys, the pose estimator
// anchored at the world's origin (so map coordinates are world coordinates), the sonar set up
// for the world, every rate limit scaled by the speed and the localisation's correlation times
// divided by it (live localisation stays off). state_dir and the API port are the
// caller's (command line). Keys are the documented ones (docs/config.md).
[[nodiscard]] nlohmann::json daemon_config(const SurveyRunOptions& options, const World& world,
                                           const protocol::SonarMounting& mounting);

struct SurveyRunStats {
  std::uint64_t pings = 0;
  // Whether the head kept up (SeanetHeadStats): pings sent late, the time they lost and the
  // pings a head on time would have sent in it. pings + pings_lost is what was commanded.
  std::uint64_t pings_late = 0;
  double late_s = 0.0;
  double pings_lost = 0.0;
  double render_mean_ms = 0.0;
  double render_max_ms = 0.0;
  std::uint64_t rov_replies = 0;
  std::uint64_t tether_sentences = 0;
  std::uint64_t gps_epochs = 0;
  std::uint64_t gps_dropouts = 0;  // times the fix was lost
};

// The figures as JSON (`cavemap sim --stats FILE`, the demo's summary): the pings commanded
// (sent + lost), sent, late, lost and their share of the commanded, and the render times.
[[nodiscard]] nlohmann::json stats_json(const SurveyRunStats& stats);

class SurveyRun {
 public:
  // Builds the world and the survey, opens the four ptys. Nothing moves until start().
  static tl::expected<std::unique_ptr<SurveyRun>, std::string> create(boost::asio::io_context& io,
                                                                      SurveyRunOptions options);
  ~SurveyRun();
  SurveyRun(const SurveyRun&) = delete;
  SurveyRun& operator=(const SurveyRun&) = delete;

  // Survey time 0 is now. The head is already powered (it boots while the host connects).
  void start();
  void stop();

  [[nodiscard]] double survey_time_s() const;  // clamped to [0, duration]
  [[nodiscard]] bool finished() const { return survey_time_s() >= survey_->duration_s(); }
  [[nodiscard]] SurveyState state() const { return survey_->at(survey_time_s()); }
  [[nodiscard]] const Survey& survey() const { return *survey_; }
  [[nodiscard]] const World& world() const { return *world_; }
  [[nodiscard]] const SurveyRunOptions& options() const { return options_; }
  // The head's figures are complete once stop() has joined its thread (0 pings before).
  [[nodiscard]] SurveyRunStats stats() const;
  [[nodiscard]] std::filesystem::path device_path(std::string_view role) const {
    return options_.pty_dir / role;
  }
  // The ground truth and the run's parameters (see the top of this file).
  [[nodiscard]] nlohmann::json truth_json() const;

  SurveyRun(boost::asio::io_context& io, SurveyRunOptions options,
            std::shared_ptr<const World> world, std::shared_ptr<const Survey> survey);

 private:
  void watch_gps();
  void stop_head();

  boost::asio::io_context& io_;
  boost::asio::io_context head_io_;  // the sonar head's own loop and thread
  std::thread head_thread_;
  SurveyRunOptions options_;
  std::shared_ptr<const World> world_;
  std::shared_ptr<const Survey> survey_;
  std::unique_ptr<SeanetHead> head_;
  std::unique_ptr<rov::VideoRayPro3Sim> rov_;
  std::unique_ptr<SimSmartTether> tether_;
  std::unique_ptr<SimGpsReceiver> gps_;
  boost::asio::steady_timer gps_timer_;
  std::chrono::steady_clock::time_point start_{};
  std::int64_t start_ns_ = 0;
  std::shared_ptr<std::atomic<std::int64_t>> start_ns_holder_;  // read on the head's thread
  bool started_ = false;
  bool gps_fix_ = true;
  std::uint64_t gps_dropouts_ = 0;
};

// The truth file read back: the world rebuilt from its name and seed.
struct RunTruth {
  std::shared_ptr<const World> world;
  SurveyRunOptions options;
  double duration_s = 0.0;
};
[[nodiscard]] tl::expected<RunTruth, std::string> read_truth(const std::filesystem::path& file);

}  // namespace cavemap::sim::world
