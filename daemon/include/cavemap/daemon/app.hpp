#pragma once
// cavemapd's composition root: one io_context thread owns every device, the bus and the API.
//
// run() starts the sessions and the API, tells systemd READY, pings the watchdog from the loop
// (so a stuck loop gets the daemon restarted), and returns after SIGTERM/SIGINT once every
// component has stopped and flushed. SIGHUP reopens log files.

#include <chrono>
#include <functional>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include <spdlog/logger.h>
#include <boost/asio/io_context.hpp>
#include <boost/asio/signal_set.hpp>
#include <boost/asio/steady_timer.hpp>
#include <nlohmann/json.hpp>

#include "cavemap/daemon/api_server.hpp"
#include "cavemap/daemon/component.hpp"
#include "cavemap/daemon/config.hpp"
#include "cavemap/daemon/notify.hpp"
#include "cavemap/daemon/storage_guard.hpp"
#include "cavemap/daemon/watch_hub.hpp"
#include "cavemap/drivers/bus.hpp"
#include "cavemap/drivers/device_session.hpp"
#include "cavemap/drivers/environment.hpp"
#include "cavemap/drivers/raw_sink.hpp"

namespace cavemap::daemon {

class MapWorker;

class App {
 public:
  explicit App(DaemonConfig config);
  ~App();
  App(const App&) = delete;
  App& operator=(const App&) = delete;

  // Blocks on the event loop until stopped. Returns the process exit code.
  int run();
  // Safe from the loop thread (signals arrive there).
  void request_stop(std::string_view why);

  [[nodiscard]] nlohmann::json status_json() const;
  [[nodiscard]] nlohmann::json devices_json() const;

 private:
  // Creates the components the configuration asks for (one line per component kind).
  void make_components();
  // Before the pose estimator is made: adopt the origin of the map being continued.
  void continue_map_frame(const MapWorker& map);
  void start_devices();
  void keep_environment();
  // Device events, pings and navigation records to the API's watch streams.
  void feed_watch_streams();
  void register_commands();
  void arm_watchdog();
  void arm_status_timer();
  void wait_for_signals();
  [[nodiscard]] std::string status_line() const;

  DaemonConfig config_;
  boost::asio::io_context io_;
  std::shared_ptr<spdlog::logger> log_;
  SystemdNotifier notifier_;
  drivers::Bus bus_;
  drivers::FanoutRawSink raw_sink_;
  drivers::Environment environment_;  // kept current from the bus (keep_environment())
  std::vector<std::unique_ptr<drivers::DeviceSession>> sessions_;
  std::unique_ptr<ApiServer> api_;
  std::unique_ptr<WatchHub> watch_;
  std::unique_ptr<StorageGuard> storage_;
  std::unique_ptr<AppContext> context_;
  std::vector<std::unique_ptr<Component>> components_;
  boost::asio::signal_set signals_;
  boost::asio::steady_timer watchdog_timer_;
  boost::asio::steady_timer status_timer_;
  std::chrono::steady_clock::time_point started_;
  bool stopping_ = false;
};

}  // namespace cavemap::daemon
