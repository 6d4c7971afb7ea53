#include "cavemap/drivers/usb/hotplug_monitor.hpp"

#include <libusb.h>

#include <array>

#include <fmt/format.h>

namespace cavemap::drivers::usb {
namespace {

int LIBUSB_CALL on_hotplug(libusb_context*, libusb_device* device, libusb_hotplug_event event,
                           void* user) {
  libusb_device_descriptor d{};
  if (libusb_get_device_descriptor(device, &d) != 0) return 0;
  std::array<std::uint8_t, 8> ports{};  // USB allows 7 tiers below the root
  const int n = libusb_get_port_numbers(device, ports.data(), static_cast<int>(ports.size()));
  HotplugEvent e;
  e.arrived = event == LIBUSB_HOTPLUG_EVENT_DEVICE_ARRIVED;
  e.id = UsbId{d.idVendor, d.idProduct};
  e.sysname = sysfs_name(
      libusb_get_bus_number(device),
      std::span<const std::uint8_t>(ports.data(), n > 0 ? static_cast<std::size_t>(n) : 0));
  static_cast<HotplugMonitor*>(user)->deliver(e);
  return 0;  // 1 would deregister the callback
}

}  // namespace

HotplugMonitor::HotplugMonitor(libusb_context* ctx, OnEvent on_event)
    : ctx_(ctx), on_event_(std::move(on_event)) {}

tl::expected<std::unique_ptr<HotplugMonitor>, std::string> HotplugMonitor::start(OnEvent on_event) {
  libusb_context* ctx = nullptr;
  if (const int rc = libusb_init(&ctx); rc != 0) {
    return tl::unexpected(fmt::format("libusb cannot start: {}", libusb_strerror(rc)));
  }
  if (libusb_has_capability(LIBUSB_CAP_HAS_HOTPLUG) == 0) {
    libusb_exit(ctx);
    return tl::unexpected(std::string("libusb has no hotplug support here"));
  }
  auto m = std::make_unique<HotplugMonitor>(ctx, std::move(on_event));
  // No ENUMERATE: the sessions look for their devices when they start; only changes matter.
  const int rc = libusb_hotplug_register_callback(
      ctx,
      static_cast<libusb_hotplug_event>(LIBUSB_HOTPLUG_EVENT_DEVICE_ARRIVED |
                                        LIBUSB_HOTPLUG_EVENT_DEVICE_LEFT),
      static_cast<libusb_hotplug_flag>(0), LIBUSB_HOTPLUG_MATCH_ANY, LIBUSB_HOTPLUG_MATCH_ANY,
      LIBUSB_HOTPLUG_MATCH_ANY, &on_hotplug, m.get(), &m->handle_);
  if (rc != LIBUSB_SUCCESS) {
    m.reset();  // the destructor calls libusb_exit
    return tl::unexpected(
        fmt::format("libusb hotplug registration failed: {}", libusb_strerror(rc)));
  }
  m->thread_ = std::thread([p = m.get()] { p->run(); });
  return m;
}

void HotplugMonitor::run() {
  while (stop_.load() == 0) {
    timeval tv{0, 250'000};  // bounded, so a stop is seen even if the wake-up is missed
    libusb_handle_events_timeout_completed(ctx_, &tv, nullptr);
  }
}

void HotplugMonitor::deliver(const HotplugEvent& e) {
  ++events_;
  if (on_event_) on_event_(e);
}

HotplugMonitor::~HotplugMonitor() {
  stop_.store(1);
  // Deregistering wakes libusb_handle_events in the thread.
  if (handle_ != 0) libusb_hotplug_deregister_callback(ctx_, handle_);
  if (thread_.joinable()) thread_.join();
  libusb_exit(ctx_);
}

}  // namespace cavemap::drivers::usb
