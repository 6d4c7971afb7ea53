#include "cavemap/daemon/notify.hpp"

#include <cstdlib>
#include <string>

#include <systemd/sd-daemon.h>

namespace cavemap::daemon {

SystemdNotifier::SystemdNotifier() {
  active_ = std::getenv("NOTIFY_SOCKET") != nullptr;
  std::uint64_t usec = 0;
  // unset_environment = 0: child processes are none of our business, but tests read it back.
  if (sd_watchdog_enabled(0, &usec) > 0 && usec > 0) {
    watchdog_ = std::chrono::microseconds(usec);
  }
}

void SystemdNotifier::send(const char* message) {
  if (active_) (void)sd_notify(0, message);
}

void SystemdNotifier::ready(std::string_view status) {
  send(("READY=1\nSTATUS=" + std::string(status)).c_str());
}
void SystemdNotifier::watchdog() {
  send("WATCHDOG=1");
}
void SystemdNotifier::status(std::string_view status) {
  send(("STATUS=" + std::string(status)).c_str());
}
void SystemdNotifier::stopping() {
  send("STOPPING=1");
}

}  // namespace cavemap::daemon
