#include "cavemap/daemon/usb_hotplug.hpp"

#include <boost/asio/io_context.hpp>
#include <boost/asio/post.hpp>

#include <fmt/ranges.h>
#include "cavemap/daemon/config.hpp"

#include "cavemap/protocol/common/log.hpp"

namespace cavemap::daemon {

UsbHotplug::UsbHotplug(AppContext& ctx) : ctx_(ctx) {}

UsbHotplug::~UsbHotplug() {
  stop();
}

std::vector<std::string> UsbHotplug::concerned(const std::vector<drivers::DeviceConfig>& devices,
                                               drivers::usb::UsbId id) {
  std::vector<std::string> out;
  for (const auto& d : devices) {
    if (d.link == drivers::DeviceConfig::Link::usb && d.usb.concerns(id)) out.push_back(d.name);
  }
  return out;
}

void UsbHotplug::start() {
  for (const auto& d : ctx_.config.devices) {
    if (d.link == drivers::DeviceConfig::Link::usb) watched_.push_back(d.name);
  }
  if (watched_.empty()) return;  // nothing to discover: libusb is not even started
  auto log = log::get("core");
  std::error_code no_usb;
  std::filesystem::path sysfs_root;
  for (const auto& d : ctx_.config.devices) {
    if (d.link == drivers::DeviceConfig::Link::usb) {
      sysfs_root = d.usb.sysfs_root;
      (void)drivers::usb::list_usb_ttys(sysfs_root, no_usb);
      break;
    }
  }
  if (no_usb) {
    // Said once: a machine without USB (a container, CI) is normal, not an error.
    log->warn(
        "no USB on this machine (no {}/bus/usb): {} stay absent; devices on fixed paths "
        "carry on",
        sysfs_root.string(), fmt::join(watched_, ", "));
  }
  std::weak_ptr<std::atomic<bool>> alive = alive_;
  boost::asio::io_context& io = ctx_.io;
  auto m =
      drivers::usb::HotplugMonitor::start([this, alive, &io](const drivers::usb::HotplugEvent& e) {
        // On libusb's thread: hand the event to the loop, which owns the sessions.
        boost::asio::post(io, [this, alive, e] {
          const auto a = alive.lock();
          if (a && *a) handle(e);
        });
      });
  if (!m) {
    unavailable_ = m.error();
    // Said once: a machine without USB (a container, CI) is normal, not an error.
    log->warn(
        "USB hotplug unavailable ({}); devices on link \"usb\" are looked up on every "
        "reopen, devices on fixed paths are unaffected",
        unavailable_);
    return;
  }
  monitor_ = std::move(*m);
  log->info("USB hotplug watching for {}", fmt::join(watched_, ", "));
}

void UsbHotplug::handle(const drivers::usb::HotplugEvent& e) {
  ++events_;
  // Departures need nothing: the session's read fails and it goes absent by itself.
  if (!e.arrived) return;
  for (const std::string& name : concerned(ctx_.config.devices, e.id)) {
    log::get(name)->info("USB {} arrived at {}: opening now", drivers::usb::to_string(e.id),
                         e.sysname);
    ++kicks_;
    ctx_.kick_device(name);
  }
}

void UsbHotplug::stop() {
  *alive_ = false;
  monitor_.reset();  // joins libusb's thread
}

std::optional<nlohmann::json> UsbHotplug::status() const {
  if (watched_.empty()) return std::nullopt;
  nlohmann::json j = {{"hotplug", monitor_ != nullptr},
                      {"watching", watched_},
                      {"events", events_},
                      {"kicks", kicks_}};
  if (!unavailable_.empty()) j["unavailable"] = unavailable_;
  return j;
}

}  // namespace cavemap::daemon
