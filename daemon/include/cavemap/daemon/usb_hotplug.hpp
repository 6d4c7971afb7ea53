#pragma once
// USB hotplug for devices on "link": "usb" (docs/gps-tether.md "Discovery"). A component that
// owns libusb's hotplug thread (drivers/usb/hotplug_monitor.hpp) and, on the event loop, asks
// the sessions a USB arrival concerns to try opening now (AppContext::kick_device) instead of
// at their next backoff retry. The sessions themselves find the tty on every open attempt, so
// hotplug only makes a plugged-in receiver appear sooner; without it (no USB at all in a
// container or CI, or libusb without hotplug) discovery still works at the backoff's pace, and
// that is said once in the log.

#include <atomic>
#include <memory>
#include <string>
#include <vector>

#include "cavemap/daemon/component.hpp"
#include "cavemap/drivers/device_config.hpp"
#include "cavemap/drivers/usb/hotplug_monitor.hpp"

namespace cavemap::daemon {

class UsbHotplug final : public Component {
 public:
  explicit UsbHotplug(AppContext& ctx);
  ~UsbHotplug() override;

  [[nodiscard]] std::string_view name() const override { return "usb"; }
  void start() override;
  void stop() override;
  [[nodiscard]] std::optional<nlohmann::json> status() const override;

  // The devices (by name) that a hotplug event for `id` may concern.
  [[nodiscard]] static std::vector<std::string> concerned(
      const std::vector<drivers::DeviceConfig>& devices, drivers::usb::UsbId id);

  // The loop-thread half of an event (public for tests: no libusb needed).
  void handle(const drivers::usb::HotplugEvent& event);

 private:
  AppContext& ctx_;
  std::vector<std::string> watched_;  // devices on link "usb"
  std::unique_ptr<drivers::usb::HotplugMonitor> monitor_;
  std::string unavailable_;  // why there is no hotplug, if there is none
  std::uint64_t events_ = 0;
  std::uint64_t kicks_ = 0;
  std::shared_ptr<std::atomic<bool>> alive_ = std::make_shared<std::atomic<bool>>(true);
};

}  // namespace cavemap::daemon
