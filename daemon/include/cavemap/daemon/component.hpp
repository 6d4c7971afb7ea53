#pragma once
// A part of cavemapd that plugs into the App: the acquisition log, the pose estimator, the ray
// road, the map worker, the map API, wall filling, the live viewer, the NMEA output, USB
// hotplug. Components are created in App::App from the config, started in order after the device
// sessions exist, and stopped in reverse order. Everything runs on the event-loop thread unless a
// component owns threads of its own (the map worker, the acquisition log's writer, the queries of
// the map API and wall filling, USB hotplug), as its header says.

#include <functional>
#include <optional>
#include <string_view>

#include <nlohmann/json.hpp>

namespace boost::asio {
class io_context;
}

namespace cavemap::drivers {
class Bus;
class FanoutRawSink;
}  // namespace cavemap::drivers

namespace cavemap::daemon {

class ApiServer;
class StorageGuard;
class WatchHub;
struct DaemonConfig;

// What a component may use. References stay valid for the App's lifetime.
struct AppContext {
  boost::asio::io_context& io;
  const DaemonConfig& config;
  drivers::Bus& bus;
  drivers::FanoutRawSink& raw_sink;  // add() a RawSink to see every byte, before framing
  ApiServer& api;                    // add_command() for requests
  WatchHub& watch;                   // add_stream() / publish() for live events
  // Try to open a device now instead of after its backoff (USB hotplug: it just appeared).
  std::function<void(std::string_view device)> kick_device;
  // Whether files may be written into the state directory (null: always).
  StorageGuard* storage = nullptr;
};

class Component {
 public:
  virtual ~Component() = default;
  // The key of this component's section in the STATUS reply ("log", "map", "pose").
  [[nodiscard]] virtual std::string_view name() const = 0;
  virtual void start() {}
  // Synchronous: flush and close here; the loop stops right after every stop() returned.
  virtual void stop() {}
  // SIGHUP: reopen files (log rotation by an outside tool).
  virtual void reopen_files() {}
  // This component's section of STATUS, if it has one.
  [[nodiscard]] virtual std::optional<nlohmann::json> status() const { return std::nullopt; }
  // A few words for systemd's STATUS= line ("map 1.2 M cells"), if any.
  [[nodiscard]] virtual std::string status_line() const { return {}; }
};

}  // namespace cavemap::daemon
