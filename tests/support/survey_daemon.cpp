#include "survey_daemon.hpp"

#include <chrono>

#include <boost/asio/executor_work_guard.hpp>

namespace cavemap::test {

namespace sw = sim::world;

SurveyDaemon::~SurveyDaemon() {
  stop_devices();
}

std::string SurveyDaemon::set_up(const sw::SurveyRunOptions& options,
                                 const std::function<void(nlohmann::json&)>& adjust) {
  sw::SurveyRunOptions o = options;
  o.pty_dir = daemon.dir() / "pty";
  speed = o.speed;
  auto created = sw::SurveyRun::create(io, o);
  if (!created) return created.error();
  run = std::move(*created);
  const sw::Survey& s = run->survey();
  if (s.stations().size() < 2) return "the survey has fewer than two stations";
  end_s = s.stations()[1].scan_end_s;
  const auto spans = sw::mounting_spans(s);
  if (spans.front().end_s < end_s) return "the first two stations do not share one mounting";
  nlohmann::json config = sw::daemon_config(o, run->world(), spans.front().mounting);
  if (adjust) adjust(config);
  if (!daemon.start(config)) return daemon.error();
  return "";
}

void SurveyDaemon::play() {
  // Survey time 0 on the system clock (the logs' and streams' times are the pings' UTC receive
  // times): the mean of the clock just before and just after the start.
  const auto before = std::chrono::system_clock::now();
  run->start();
  const auto after = std::chrono::system_clock::now();
  utc0_s =
      std::chrono::duration<double>((before + (after - before) / 2).time_since_epoch()).count();
  devices = std::thread([this] {
    auto guard = boost::asio::make_work_guard(io);
    io.run();
  });
}

void SurveyDaemon::stop_devices() {
  if (!devices.joinable()) return;
  io.stop();
  devices.join();
  run->stop();
}

}  // namespace cavemap::test
