#pragma once
// The first two stations of a simulated survey (`cavemap sim`'s world and four devices on ptys)
// played into a real cavemapd, for end-to-end tests that hold the daemon's output against the
// survey's truth. The daemon runs on the configuration `cavemap sim --config-out` writes for
// the survey's first mounting, which the two stations share.
//
//   test::SurveyDaemon s;
//   ASSERT_EQ(s.set_up(options, [](nlohmann::json& config) { ... }), "");
//   auto client = s.daemon.connect();  // watch what the test needs, then
//   s.play();                          // the devices move; survey time 0 is now
//   ... until s.end_s ...
//   s.stop_devices();

#include <functional>
#include <memory>
#include <string>
#include <thread>

#include <boost/asio/io_context.hpp>
#include <nlohmann/json.hpp>

#include "cavemap/sim/world/survey_run.hpp"
#include "daemon_process.hpp"

namespace cavemap::test {

struct SurveyDaemon {
  ~SurveyDaemon();

  // Builds the survey and starts the daemon on its configuration, edited by `adjust`. The
  // reason it could not, or "".
  std::string set_up(const sim::world::SurveyRunOptions& options,
                     const std::function<void(nlohmann::json& config)>& adjust = {});
  // Starts the survey (its time 0 is now, on both clocks) and runs the devices on a thread.
  void play();
  // Stops the devices (the daemon keeps running).
  void stop_devices();
  // The survey time of a UTC time stamp (seconds): what a ping received then saw.
  [[nodiscard]] double survey_time(double utc_s) const { return (utc_s - utc0_s) * speed; }
  [[nodiscard]] const sim::world::Survey& survey() const { return run->survey(); }

  DaemonProcess daemon;
  boost::asio::io_context io;
  std::unique_ptr<sim::world::SurveyRun> run;
  double speed = 1.0;
  double end_s = 0.0;   // survey time when the second station's scan ends
  double utc0_s = 0.0;  // survey time 0 on the system clock
  std::thread devices;
};

}  // namespace cavemap::test
