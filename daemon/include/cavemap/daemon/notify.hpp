#pragma once
// systemd readiness and watchdog notifications (sd_notify(3)); harmless without systemd.

#include <chrono>
#include <optional>
#include <string_view>

namespace cavemap::daemon {

class SystemdNotifier {
 public:
  SystemdNotifier();
  // True when NOTIFY_SOCKET was set at start: there is someone to tell.
  [[nodiscard]] bool active() const { return active_; }
  // WatchdogSec= of the unit, if the watchdog is on; ping at half of it.
  [[nodiscard]] std::optional<std::chrono::microseconds> watchdog_interval() const {
    return watchdog_;
  }
  void ready(std::string_view status);
  void watchdog();
  void status(std::string_view status);
  void stopping();

 private:
  void send(const char* message);
  bool active_ = false;
  std::optional<std::chrono::microseconds> watchdog_;
};

}  // namespace cavemap::daemon
