#pragma once
// One survey's device records in time order, as the drivers publish them on cavemapd's bus, but
// without pseudo-terminals, serial timing or a daemon: the boat GPS's and the Smart Tether's
// sentences from the simulators' own generators (sim/gps_receiver.hpp, sim/smart_tether.hpp,
// with the run's device errors, survey_run.hpp) decoded by the production NMEA decoder, the
// ROV's depth and heading quantised as the Pro III reports them, and the sonar's pings rendered
// by the echo model at the head's true pose. A pose estimator fed with them places rays as
// cavemapd would (but for the serial lines' timing), as fast as the echo model renders, and the
// survey is the truth to compare with: the localisation's benchmark and tests iterate on it,
// and the end-to-end test then checks the same thing through cavemapd.
//
// Times: survey second t is steady_ns(t) on the records' monotonic clock and utc_ns(t) in UTC.
// Everything is deterministic for the run's seed.

#include <cstddef>
#include <cstdint>
#include <functional>
#include <limits>
#include <memory>
#include <string_view>

#include "cavemap/protocol/records.hpp"
#include "cavemap/sim/world/survey.hpp"
#include "cavemap/sim/world/survey_run.hpp"
#include "cavemap/sim/world/world.hpp"

namespace cavemap::sim::world {

struct SurveyFeedOptions {
  double start_s = 0.0;  // the stretch of the survey to play
  double end_s = std::numeric_limits<double>::infinity();
  // The head as the generated configuration sets it up (survey_run.cpp): 300 bins of 0.1 m,
  // 1.8° steps, continuous, at the Micron's 12.8 pings/s.
  std::size_t bins = 300;
  double bin_length_m = 0.1;
  int step_units = 32;
  double pings_per_s = 12.8;
  double gps_period_s = 1.0;
  double tether_period_s = 0.2;
  double rov_period_s = 0.05;
  std::int64_t steady_origin_ns = 1'000'000'000'000;       // survey time 0 on the steady clock
  std::int64_t utc_origin_ns = 1'710'165'600'000'000'000;  // 2024-03-11 14:00 UTC
};

class SurveyFeed {
 public:
  // The run's world, survey name, seed, noise levels and tether mode (pty_dir and speed are not
  // used: the feed plays at survey time).
  static tl::expected<std::unique_ptr<SurveyFeed>, std::string> create(
      const SurveyRunOptions& run, SurveyFeedOptions options = {});

  // Calls f(device, record) for every record, in time order (ties: gps, tether, rov, sonar),
  // from start_s to the end of the stretch.
  void play(const std::function<void(std::string_view device, const protocol::Record&)>& f) const;

  [[nodiscard]] std::int64_t steady_ns(double t_s) const;
  [[nodiscard]] double survey_s(std::int64_t steady_ns) const;
  [[nodiscard]] const World& world() const { return *world_; }
  [[nodiscard]] const Survey& survey() const { return *survey_; }
  [[nodiscard]] std::shared_ptr<const World> world_ptr() const { return world_; }
  [[nodiscard]] std::shared_ptr<const Survey> survey_ptr() const { return survey_; }
  [[nodiscard]] const SurveyRunOptions& run() const { return run_; }
  [[nodiscard]] const SurveyFeedOptions& options() const { return options_; }
  [[nodiscard]] double end_s() const;

  SurveyFeed(SurveyRunOptions run, SurveyFeedOptions options, std::shared_ptr<const World> world,
             std::shared_ptr<const Survey> survey);

 private:
  SurveyRunOptions run_;
  SurveyFeedOptions options_;
  std::shared_ptr<const World> world_;
  std::shared_ptr<const Survey> survey_;
};

}  // namespace cavemap::sim::world
