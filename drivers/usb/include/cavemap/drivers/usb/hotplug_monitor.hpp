#pragma once
// USB arrivals and departures from libusb's hotplug API (docs/protocols/nmea-kcf.md, "USB GPS
// receivers"), on a small thread of its own that runs libusb_handle_events; the owner posts each
// event to its event loop. libusb may report an arrival twice, or a departure it never reported the
// arrival of: the events are hints ("look again now"), so handling them twice must be harmless.

#include <atomic>
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <thread>

#include <tl/expected.hpp>

#include "cavemap/drivers/usb/usb_discovery.hpp"

struct libusb_context;

namespace cavemap::drivers::usb {

struct HotplugEvent {
  bool arrived = true;  // false: left
  UsbId id;
  std::string sysname;  // "1-1.2"
};

class HotplugMonitor {
 public:
  using OnEvent = std::function<void(const HotplugEvent&)>;  // runs on the monitor's thread

  // Fails with a reason when there is no USB here (libusb cannot start: no usbfs in a
  // container) or libusb has no hotplug support on this platform.
  static tl::expected<std::unique_ptr<HotplugMonitor>, std::string> start(OnEvent on_event);

  ~HotplugMonitor();
  HotplugMonitor(const HotplugMonitor&) = delete;
  HotplugMonitor& operator=(const HotplugMonitor&) = delete;

  [[nodiscard]] std::uint64_t events() const { return events_.load(); }

  // Public for the C callback only.
  void deliver(const HotplugEvent& e);
  HotplugMonitor(libusb_context* ctx, OnEvent on_event);

 private:
  void run();

  libusb_context* ctx_;
  OnEvent on_event_;
  int handle_ = 0;  // libusb_hotplug_callback_handle
  std::atomic<int> stop_{0};
  std::atomic<std::uint64_t> events_{0};
  std::thread thread_;
};

}  // namespace cavemap::drivers::usb
