#pragma once
// The "nmea" section of cavemapd.json: the ROV's estimated position as NMEA 0183, for chart
// plotters and gpsd (docs/georeferencing.md, docs/config.md).
//
// Outputs, not devices: a TCP port that clients only read, and optionally a serial port or a
// pseudo-terminal for a plotter on a cable. None of them may be the path of a configured device:
// cavemap writes only to the sonar head among the ROV's devices, and NMEA written to the ROV's
// or the tether's line is bytes that device never asked for. The configuration refuses such a
// path, and the output checks again, through symlinks, every time it opens.

#include <filesystem>
#include <string>
#include <vector>

#include <boost/asio/ip/address.hpp>
#include <boost/asio/ip/network_v4.hpp>
#include <boost/asio/ip/network_v6.hpp>

#include "cavemap/drivers/device_config.hpp"
#include "cavemap/protocol/common/config_keys.hpp"
#include "cavemap/protocol/common/config_reader.hpp"
#include "cavemap/protocol/nmea/position_report.hpp"

namespace cavemap::daemon {

struct NmeaOutputConfig {
  bool enabled = true;
  std::string bind = "127.0.0.1";
  unsigned port = 10110;  // IANA's "nmea-0183"; 0: any free port (STATUS nmea.port says which)
  // Client networks allowed to connect; required when bind is not a loopback address. The
  // stream takes no requests, so there is nothing a token could ride on: who may read the
  // ROV's position is decided by address.
  std::vector<boost::asio::ip::network_v4> allow_v4;
  std::vector<boost::asio::ip::network_v6> allow_v6;
  std::size_t max_clients = 8;
  std::size_t max_queue_bytes = 64 * 1024;  // a client this far behind is dropped
  double rate_hz = 1.0;
  protocol::nmea::PositionSentences sentences;
  // A plotter on a cable: a serial port written at `serial_baud` (empty: none).
  std::string serial_path;
  unsigned serial_baud = 4800;
  // A pseudo-terminal for a program that wants a serial port (empty: none): the daemon
  // creates it and points this symlink at its slave.
  std::string pty_link;
  // Filled by parse_config from the devices section, enabled or not: what an output must
  // never be, checked again at each open.
  std::vector<std::string> device_paths;
  std::vector<drivers::usb::UsbMatch> device_usb;
};

// Reads the "nmea" section. `devices` are every configured device, enabled or not (a disabled
// device's line is still that device's). Throws protocol::ConfigError naming the key.
NmeaOutputConfig parse_nmea_output(protocol::ConfigNode& node,
                                   const std::vector<drivers::DeviceConfig>& devices);

// The section's keys and defaults ("serial.baud"), for the docs and sample check.
[[nodiscard]] protocol::KeyDefaults nmea_output_defaults();

// Whether a client at `address` may read the stream: loopback always, else an address inside
// one of the allowed networks (an IPv4-mapped IPv6 address as its IPv4 address).
[[nodiscard]] bool address_allowed(const NmeaOutputConfig& config,
                                   const boost::asio::ip::address& address);

// Whether `path` is, or resolves to the same file as, one of `device_paths`; the device path
// it matches, if so. Paths that do not exist compare lexically (after normalisation).
[[nodiscard]] std::optional<std::string> same_device_path(
    const std::string& path, const std::vector<std::string>& device_paths);

}  // namespace cavemap::daemon
