#include "cavemap/drivers/device_config.hpp"

#include <fmt/format.h>
#include <fmt/ranges.h>
#include <nlohmann/json.hpp>

#include "cavemap/drivers/driver_registry.hpp"
#include "cavemap/drivers/port_holders.hpp"
#include "cavemap/protocol/common/log.hpp"

namespace cavemap::drivers {

std::string DeviceConfig::describe_link() const {
  if (link == Link::usb) return fmt::format("{}@{}", usb.describe(), serial.baud);
  return link == Link::serial ? "serial:" + serial.describe()
                              : fmt::format("tcp:{}:{}", tcp.host, tcp.port);
}

TransportFactory DeviceConfig::transport_factory() const {
  if (link == Link::tcp) {
    return [settings = tcp](boost::asio::io_context& io)
               -> tl::expected<std::shared_ptr<Transport>, std::error_code> {
      return std::make_shared<TcpTransport>(io, settings);
    };
  }
  if (link == Link::usb) {
    // Looked up on every attempt: the tty number changes with plug order.
    return [settings = serial, match = usb](boost::asio::io_context& io)
               -> tl::expected<std::shared_ptr<Transport>, std::error_code> {
      std::error_code ec;
      const auto found = usb::find(match, ec);
      if (!found) return tl::unexpected(ec ? ec : std::make_error_code(std::errc::no_such_device));
      SerialSettings s = settings;
      s.path = (match.dev_root / found->tty).string();
      auto t = SerialTransport::open(io, s);
      if (!t) return tl::unexpected(t.error());
      return std::shared_ptr<Transport>(std::move(*t));
    };
  }
  return [settings = serial, name = name,
          said = std::make_shared<std::string>()](boost::asio::io_context& io)
             -> tl::expected<std::shared_ptr<Transport>, std::error_code> {
    auto t = SerialTransport::open(io, settings);
    if (!t) {
      if (t.error() == std::errc::device_or_resource_busy) {
        // Name who has it, once per change: the session retries every second.
        const auto holders = port_holders(settings.path);
        const std::string who = holders.empty() ? "a process this one may not see"
                                                : fmt::format("{}", fmt::join(holders, ", "));
        if (who != *said) {
          log::get(name)->error(
              "{} is in use by {}: another cavemapd on the same "
              "devices, or a terminal program? (docs/install.md)",
              settings.path, who);
          *said = who;
        }
      }
      return tl::unexpected(t.error());
    }
    said->clear();
    return std::shared_ptr<Transport>(std::move(*t));
  };
}

namespace {

// link "usb": usb_ids, usb_bridge_ids, usb_serial (docs/config.md).
std::vector<usb::UsbId> read_usb_ids(protocol::ConfigNode& node, std::string_view key,
                                     std::span<const usb::UsbId> fallback) {
  const nlohmann::json* v = node.raw(key);
  if (v == nullptr) return {fallback.begin(), fallback.end()};
  if (!v->is_array()) node.fail(key, "expected an array of \"vvvv:pppp\" strings");
  std::vector<usb::UsbId> ids;
  for (const nlohmann::json& e : *v) {
    const auto id = e.is_string() ? usb::parse_usb_id(e.get<std::string>()) : std::nullopt;
    if (!id) node.fail(key, fmt::format("{} is not a \"vvvv:pppp\" USB ID", e.dump()));
    ids.push_back(*id);
  }
  return ids;
}

void parse_usb_match(protocol::ConfigNode& node, const std::string& name, usb::UsbMatch& m) {
  // Only the GPS role looks for GPS receivers by default; any other role names its adapter.
  const std::span<const usb::UsbId> none;
  m.ids = read_usb_ids(node, "usb_ids", name == "gps" ? usb::default_gps_ids() : none);
  m.bridge_ids = read_usb_ids(node, "usb_bridge_ids", usb::default_bridge_ids());
  m.serial = node.get_string("usb_serial", "");
  if (m.ids.empty() && m.serial.empty()) {
    node.fail("usb_serial", "required: with no usb_ids, only a serial number can pick the device");
  }
}

}  // namespace

DeviceConfig parse_device_config(protocol::ConfigNode& node, const std::string& name,
                                 std::string_view default_driver) {
  DeviceConfig c;
  c.name = name;
  c.enabled = node.get_bool("enabled", true);

  std::string names;
  for (const DriverEntry& e : driver_entries()) {
    names += names.empty() ? "" : ", ";
    names += e.name;
  }
  c.driver = node.get_string("driver", std::string(default_driver));
  const DriverEntry* entry = find_driver(c.driver);
  if (entry == nullptr) {
    node.fail("driver", fmt::format("\"{}\" is not a known driver ({})", c.driver, names));
  }

  const std::string link = node.get_choice("link", "serial", {"serial", "tcp", "usb"});
  c.link = link == "tcp"   ? DeviceConfig::Link::tcp
           : link == "usb" ? DeviceConfig::Link::usb
                           : DeviceConfig::Link::serial;
  if (c.link == DeviceConfig::Link::usb) parse_usb_match(node, name, c.usb);
  if (c.link != DeviceConfig::Link::tcp) {
    SerialSettings& s = c.serial;
    if (c.link == DeviceConfig::Link::serial) {
      s.path = node.get_string("path", "/dev/cavemap/" + name);
      if (s.path.empty()) node.fail("path", "must not be empty");
    } else if (node.has("path")) {
      node.fail("path", "not used with \"link\": \"usb\" (the tty is found by USB ID)");
    }
    const auto baud = node.get_int("baud", entry->default_baud, 0, 100'000'000);
    if (!is_supported_baud(static_cast<unsigned>(baud))) {
      node.fail("baud", fmt::format("{} is not a supported baud rate", baud));
    }
    s.baud = static_cast<unsigned>(baud);
    s.data_bits = static_cast<unsigned>(node.get_int("data_bits", 8, 5, 8));
    const std::string parity = node.get_choice("parity", "none", {"none", "odd", "even"});
    s.parity = parity == "odd"    ? SerialSettings::Parity::odd
               : parity == "even" ? SerialSettings::Parity::even
                                  : SerialSettings::Parity::none;
    s.stop_bits = node.get_int("stop_bits", 1, 1, 2) == 2 ? SerialSettings::StopBits::two
                                                          : SerialSettings::StopBits::one;
    const std::string flow =
        node.get_choice("flow_control", "none", {"none", "software", "hardware"});
    s.flow_control = flow == "software"   ? SerialSettings::FlowControl::software
                     : flow == "hardware" ? SerialSettings::FlowControl::hardware
                                          : SerialSettings::FlowControl::none;
    s.max_queued_bytes =
        static_cast<std::size_t>(node.get_int("max_queued_bytes", 64 * 1024, 64, 16 << 20));
  } else {
    c.tcp.host = node.get_string("host", "127.0.0.1");
    if (c.tcp.host.empty()) node.fail("host", "must not be empty");
    c.tcp.port = static_cast<unsigned>(node.get_int("port", 0, 1, 65535));
    if (!node.has("port")) node.fail("port", "required when link is \"tcp\"");
    c.tcp.max_queued_bytes =
        static_cast<std::size_t>(node.get_int("max_queued_bytes", 64 * 1024, 64, 16 << 20));
  }
  c.reopen.initial = std::chrono::milliseconds(node.get_int("reopen_initial_ms", 100, 10, 60'000));
  c.reopen.max = std::chrono::milliseconds(
      node.get_int("reopen_max_ms", 1000, c.reopen.initial.count(), 600'000));

  c.make_driver = entry->configure(node);
  node.finish();
  return c;
}

}  // namespace cavemap::drivers
