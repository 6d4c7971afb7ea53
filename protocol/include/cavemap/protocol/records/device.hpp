#pragma once
// Device state changes, published on the bus (and logged as daemon events).

#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>

#include "cavemap/protocol/common/enum_names.hpp"
#include "cavemap/protocol/common/rx_time.hpp"

namespace cavemap::protocol {

enum class DeviceState : std::uint8_t {
  absent,       // the path does not exist or cannot be opened; retrying with backoff
  opening,      // the port is open, nothing valid received yet
  handshaking,  // the driver is bringing the device up (e.g. the sonar's boot sequence)
  streaming,    // valid frames are arriving
  silent,       // open, but no valid frame for longer than the driver's silence timeout
  error,        // the driver gave up until the port is reopened (message says why)
  count_,
};
inline constexpr EnumNames<DeviceState, 6> kDeviceStateNames{{{
    {DeviceState::absent, "absent"},
    {DeviceState::opening, "opening"},
    {DeviceState::handshaking, "handshaking"},
    {DeviceState::streaming, "streaming"},
    {DeviceState::silent, "silent"},
    {DeviceState::error, "error"},
}}};
static_assert(
    kDeviceStateNames.names_each_value_once(static_cast<std::size_t>(DeviceState::count_)));

[[nodiscard]] std::string_view to_string(DeviceState s);

struct DeviceEvent {
  RxTime time;
  std::string device;  // "sonar", "rov", "tether", "gps"
  DeviceState state = DeviceState::absent;
  std::string message;  // why, in words
};

}  // namespace cavemap::protocol
