#pragma once
// The table of device drivers (gpsd's drivers.c). Adding a driver: implement DeviceDriver in
// drivers/<family>/, write its configure function, add one entry in src/driver_registry.cpp.

#include <span>
#include <string_view>

#include "cavemap/drivers/device_config.hpp"

namespace cavemap::drivers {

struct DriverEntry {
  std::string_view name;
  std::string_view description;
  unsigned default_baud;
  // The wire format its bytes decode with (protocol/wire_formats.hpp), so that `cavemap
  // decode` reads a log by the driver it names; empty: the driver decodes nothing (raw).
  std::string_view wire_format;
  // Reads the driver's keys from the device's config object and returns a factory for
  // instances with those settings. Throws protocol::ConfigError naming the key.
  DriverFactory (*configure)(protocol::ConfigNode& device_node);
  // The driver's own keys with their defaults (docs/config.md lists them under the driver).
  protocol::KeyDefaults (*keys)();
};

[[nodiscard]] std::span<const DriverEntry> driver_entries();
[[nodiscard]] const DriverEntry* find_driver(std::string_view name);

}  // namespace cavemap::drivers
