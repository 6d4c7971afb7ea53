#pragma once
// The configuration of one device (config key devices.<name>): how to reach it and which
// driver speaks to it. The driver's own keys sit in the same object and are read by the driver.

#include <functional>
#include <memory>
#include <string>

#include "cavemap/drivers/device_driver.hpp"
#include "cavemap/drivers/device_session.hpp"
#include "cavemap/drivers/serial_transport.hpp"
#include "cavemap/drivers/tcp_transport.hpp"
#include "cavemap/drivers/usb/usb_discovery.hpp"
#include "cavemap/protocol/common/config_keys.hpp"
#include "cavemap/protocol/common/config_reader.hpp"
#include "cavemap/protocol/common/enum_names.hpp"

namespace cavemap::drivers {

using DriverFactory = std::function<std::unique_ptr<DeviceDriver>()>;

struct DeviceConfig {
  // usb: a serial device found by USB ID (and serial number) on every open attempt, instead
  // of a fixed path (drivers/usb, docs/gps-tether.md "Discovery").
  enum class Link { serial, tcp, usb };

  std::string name;  // "sonar", "rov", "tether", "gps"
  bool enabled = true;
  std::string driver;
  Link link = Link::serial;
  SerialSettings serial;
  TcpSettings tcp;
  usb::UsbMatch usb;  // link usb; `serial` holds the line settings (its path is unused)
  ReopenBackoff reopen;
  DriverFactory make_driver;  // options already parsed and validated

  [[nodiscard]] std::string describe_link() const;
  [[nodiscard]] TransportFactory transport_factory() const;
};

inline constexpr EnumNames<DeviceConfig::Link, 3> kLinkNames{{{
    {DeviceConfig::Link::serial, "serial"},
    {DeviceConfig::Link::tcp, "tcp"},
    {DeviceConfig::Link::usb, "usb"},
}}};

// devices.<name> before its keys are read: the defaults of that role with that driver (the
// path /dev/cavemap/<name>, the driver's baud; the GPS receivers' USB IDs for "gps").
[[nodiscard]] DeviceConfig default_device_config(const std::string& name,
                                                 std::string_view default_driver);

// The keys `c`'s link reads, with `c`'s values (default_device_config's, for the defaults),
// the driver's own keys left out.
[[nodiscard]] protocol::KeyDefaults device_defaults(const DeviceConfig& c);
// Every common key of any link, as docs/config.md lists them ("devices.<role>").
[[nodiscard]] protocol::KeyDefaults device_documented_keys();

// Reads devices.<name>: the common keys, then the driver's own, then rejects unknown keys.
// `default_driver` applies when the "driver" key is absent. Throws protocol::ConfigError.
DeviceConfig parse_device_config(protocol::ConfigNode& node, const std::string& name,
                                 std::string_view default_driver);

}  // namespace cavemap::drivers
