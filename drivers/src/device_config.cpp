#include "cavemap/drivers/device_config.hpp"

#include <fmt/format.h>
#include <fmt/ranges.h>
#include <nlohmann/json.hpp>

#include "cavemap/drivers/driver_registry.hpp"
#include "cavemap/drivers/port_holders.hpp"
#include "cavemap/protocol/common/config_keys.hpp"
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

using protocol::ConfigKeys;
using protocol::ConfigNode;
using protocol::key;

constexpr EnumNames<SerialSettings::Parity, 3> kParityNames{{{
    {SerialSettings::Parity::none, "none"},
    {SerialSettings::Parity::odd, "odd"},
    {SerialSettings::Parity::even, "even"},
}}};
constexpr EnumNames<SerialSettings::FlowControl, 3> kFlowControlNames{{{
    {SerialSettings::FlowControl::none, "none"},
    {SerialSettings::FlowControl::software, "software"},
    {SerialSettings::FlowControl::hardware, "hardware"},
}}};

std::string driver_names() {
  std::string names;
  for (const DriverEntry& e : driver_entries()) {
    names += names.empty() ? "" : ", ";
    names += e.name;
  }
  return names;
}

// link "usb": usb_ids, usb_bridge_ids, usb_serial (docs/config.md).
protocol::ConfigKey<usb::UsbMatch> usb_id_list(std::string_view name,
                                               std::vector<usb::UsbId> usb::UsbMatch::*field) {
  return protocol::custom<usb::UsbMatch>(
      name,
      [name, field](ConfigNode& node, usb::UsbMatch& m) {
        const nlohmann::json* v = node.raw(name);
        if (v == nullptr) return;
        if (!v->is_array()) node.fail(name, "expected an array of \"vvvv:pppp\" strings");
        std::vector<usb::UsbId> ids;
        for (const nlohmann::json& e : *v) {
          const auto id = e.is_string() ? usb::parse_usb_id(e.get<std::string>()) : std::nullopt;
          if (!id) node.fail(name, fmt::format("{} is not a \"vvvv:pppp\" USB ID", e.dump()));
          ids.push_back(*id);
        }
        m.*field = std::move(ids);
      },
      [field](const usb::UsbMatch& m) {
        nlohmann::json out = nlohmann::json::array();
        for (const usb::UsbId& id : m.*field) out.push_back(usb::to_string(id));
        return out;
      });
}

// The keys every device has, whatever its link.
const ConfigKeys<DeviceConfig>& common_keys() {
  using D = DeviceConfig;
  static const ConfigKeys<D> keys = {
      key("enabled", &D::enabled),
      protocol::custom<D>(
          "driver",
          [](ConfigNode& node, D& c) {
            c.driver = node.get_string("driver", c.driver);
            const DriverEntry* entry = find_driver(c.driver);
            if (entry == nullptr) {
              node.fail("driver",
                        fmt::format("\"{}\" is not a known driver ({})", c.driver, driver_names()));
            }
            c.serial.baud = entry->default_baud;  // the line's default is the driver's
          },
          [](const D& c) { return nlohmann::json(c.driver); })
          .described_as("the role's: sonar `\"seanet\"`, rov `\"videoray-pro3\"`, tether "
                        "`\"kcf-tether\"`, gps `\"nmea-gps\"`"),
      key("link", &D::link, kLinkNames),
  };
  return keys;
}

// link "serial" only.
const ConfigKeys<SerialSettings>& path_keys() {
  static const ConfigKeys<SerialSettings> keys = {
      protocol::custom<SerialSettings>(
          "path",
          [](ConfigNode& node, SerialSettings& s) {
            s.path = node.get_string("path", s.path);
            if (s.path.empty()) node.fail("path", "must not be empty");
          },
          [](const SerialSettings& s) { return nlohmann::json(s.path); })
          .described_as("`/dev/cavemap/<role>`"),
  };
  return keys;
}

// links "serial" and "usb": the line.
const ConfigKeys<SerialSettings>& line_keys() {
  using S = SerialSettings;
  static const ConfigKeys<S> keys = {
      protocol::custom<S>(
          "baud",
          [](ConfigNode& node, S& s) {
            const auto baud = node.get_int("baud", s.baud, 0, 100'000'000);
            if (!is_supported_baud(static_cast<unsigned>(baud))) {
              node.fail("baud", fmt::format("{} is not a supported baud rate", baud));
            }
            s.baud = static_cast<unsigned>(baud);
          },
          [](const S& s) { return nlohmann::json(s.baud); })
          .described_as("the driver's default"),
      key("data_bits", &S::data_bits, 5, 8),
      key("parity", &S::parity, kParityNames),
      protocol::custom<S>(
          "stop_bits",
          [](ConfigNode& node, S& s) {
            const auto bits =
                node.get_int("stop_bits", s.stop_bits == S::StopBits::two ? 2 : 1, 1, 2);
            s.stop_bits = bits == 2 ? S::StopBits::two : S::StopBits::one;
          },
          [](const S& s) { return nlohmann::json(s.stop_bits == S::StopBits::two ? 2 : 1); }),
      key("flow_control", &S::flow_control, kFlowControlNames),
      key("max_queued_bytes", &S::max_queued_bytes, 64, 16 << 20),
  };
  return keys;
}

// link "tcp".
const ConfigKeys<TcpSettings>& tcp_keys() {
  using T = TcpSettings;
  static const ConfigKeys<T> keys = {
      protocol::custom<T>(
          "host",
          [](ConfigNode& node, T& t) {
            t.host = node.get_string("host", t.host);
            if (t.host.empty()) node.fail("host", "must not be empty");
          },
          [](const T& t) { return nlohmann::json(t.host); }),
      protocol::custom<T>(
          "port",
          [](ConfigNode& node, T& t) {
            t.port = static_cast<unsigned>(node.get_int("port", t.port, 1, 65535));
            if (!node.has("port")) node.fail("port", "required when link is \"tcp\"");
          },
          nullptr)
          .described_as("required"),
      key("max_queued_bytes", &T::max_queued_bytes, 64, 16 << 20),
  };
  return keys;
}

// link "usb".
const ConfigKeys<usb::UsbMatch>& usb_keys() {
  static const ConfigKeys<usb::UsbMatch> keys = {
      usb_id_list("usb_ids", &usb::UsbMatch::ids)
          .described_as("gps: the GPS receivers' IDs (u-blox 5-9 `1546:01a5`-`01a9`, MediaTek "
                        "`0e8d:3329`, PS-360 `067b:aaa0`, DeLorme `1163:0100`, `1163:0200`); "
                        "other roles: none"),
      usb_id_list("usb_bridge_ids", &usb::UsbMatch::bridge_ids)
          .described_as("FTDI `0403:6001`, Prolific `067b:2303` (BU-353), Silicon Labs "
                        "`10c4:ea60`, `10c4:ea71`, ATEN `0557:2008`"),
      key("usb_serial", &usb::UsbMatch::serial),
  };
  return keys;
}

const ConfigKeys<ReopenBackoff>& reopen_keys() {
  static const ConfigKeys<ReopenBackoff> keys = {
      key("reopen_initial_ms", &ReopenBackoff::initial, 10, 60'000),
      protocol::custom<ReopenBackoff>(
          "reopen_max_ms",
          [](ConfigNode& node, ReopenBackoff& r) {
            r.max = std::chrono::milliseconds(
                node.get_int("reopen_max_ms", r.max.count(), r.initial.count(), 600'000));
          },
          [](const ReopenBackoff& r) { return nlohmann::json(r.max.count()); }),
  };
  return keys;
}

}  // namespace

DeviceConfig default_device_config(const std::string& name, std::string_view default_driver) {
  DeviceConfig c;
  c.name = name;
  c.driver = default_driver;
  if (const DriverEntry* entry = find_driver(c.driver)) c.serial.baud = entry->default_baud;
  c.serial.path = "/dev/cavemap/" + name;
  // Only the GPS role looks for GPS receivers by default; any other role names its adapter.
  if (name == "gps") c.usb.ids.assign(usb::default_gps_ids().begin(), usb::default_gps_ids().end());
  c.usb.bridge_ids.assign(usb::default_bridge_ids().begin(), usb::default_bridge_ids().end());
  return c;
}

DeviceConfig parse_device_config(protocol::ConfigNode& node, const std::string& name,
                                 std::string_view default_driver) {
  DeviceConfig c = default_device_config(name, default_driver);
  read_keys(node, common_keys(), c);
  if (c.link == DeviceConfig::Link::usb) {
    read_keys(node, usb_keys(), c.usb);
    if (c.usb.ids.empty() && c.usb.serial.empty()) {
      node.fail("usb_serial",
                "required: with no usb_ids, only a serial number can pick the device");
    }
  }
  if (c.link == DeviceConfig::Link::serial) {
    read_keys(node, path_keys(), c.serial);
  } else if (c.link == DeviceConfig::Link::usb && node.has("path")) {
    node.fail("path", "not used with \"link\": \"usb\" (the tty is found by USB ID)");
  }
  if (c.link == DeviceConfig::Link::tcp) {
    read_keys(node, tcp_keys(), c.tcp);
  } else {
    read_keys(node, line_keys(), c.serial);
  }
  read_keys(node, reopen_keys(), c.reopen);
  c.make_driver = find_driver(c.driver)->configure(node);
  node.finish();
  return c;
}

protocol::KeyDefaults device_defaults(const DeviceConfig& c) {
  protocol::KeyDefaults out;
  add_defaults(out, "", common_keys(), c);
  if (c.link == DeviceConfig::Link::serial) add_defaults(out, "", path_keys(), c.serial);
  if (c.link == DeviceConfig::Link::tcp) add_defaults(out, "", tcp_keys(), c.tcp);
  if (c.link != DeviceConfig::Link::tcp) add_defaults(out, "", line_keys(), c.serial);
  if (c.link == DeviceConfig::Link::usb) add_defaults(out, "", usb_keys(), c.usb);
  add_defaults(out, "", reopen_keys(), c.reopen);
  return out;
}

protocol::KeyDefaults device_documented_keys() {
  protocol::KeyDefaults out;
  const DeviceConfig c = default_device_config("<role>", "raw");
  add_defaults(out, "", common_keys(), c);
  add_defaults(out, "", path_keys(), c.serial);
  add_defaults(out, "", line_keys(), c.serial);
  // tcp's max_queued_bytes is the same key as the line's, with the same default.
  protocol::KeyDefaults tcp;
  add_defaults(tcp, "", tcp_keys(), c.tcp);
  for (protocol::KeyDefault& k : tcp) {
    if (k.path != "max_queued_bytes") out.push_back(std::move(k));
  }
  add_defaults(out, "", usb_keys(), c.usb);
  add_defaults(out, "", reopen_keys(), c.reopen);
  return out;
}

}  // namespace cavemap::drivers
