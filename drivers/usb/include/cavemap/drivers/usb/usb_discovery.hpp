#pragma once
// Finding a USB serial device's tty (docs/protocols/nmea-kcf.md, "USB GPS receivers"): a table of
// USB IDs, and the sysfs walk from a USB device to the ttyUSB/ttyACM node its kernel driver made.
// Nothing here claims or opens a USB interface; the kernel's serial driver owns it.
//
// Device numbers follow plug order, not ports, and every USB-serial bridge looks alike (the
// sonar and the ROV link often sit behind the same FTDI or Prolific chip). So discovery takes a
// GPS-specific ID (u-blox, MediaTek, ...) whenever it sees one, but a generic bridge only when
// its serial number is the configured one: the sonar's or the ROV's adapter is never taken.

#include <cstdint>
#include <filesystem>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <system_error>
#include <vector>

namespace cavemap::drivers::usb {

struct UsbId {
  std::uint16_t vendor = 0;
  std::uint16_t product = 0;
  friend bool operator==(const UsbId&, const UsbId&) = default;
};

// "1546:01a8" (hex, either case); nullopt for anything else.
[[nodiscard]] std::optional<UsbId> parse_usb_id(std::string_view text);
[[nodiscard]] std::string to_string(UsbId id);  // "1546:01a8"

// IDs that are GPS receivers and nothing else (gpsd.rules.in): u-blox 5-9, MediaTek, the
// PS-360 OEM, DeLorme's Cypress M8. Garmin's 091e:0003 is left out: it speaks Garmin's binary
// protocol over USB, not NMEA.
[[nodiscard]] std::span<const UsbId> default_gps_ids();
// Generic USB-serial bridges found in GPS pucks (FTDI FT232, Prolific PL2303 of the BU-353,
// Silicon Labs CP210x, ATEN UC-232A): only ever taken with a configured serial number.
[[nodiscard]] std::span<const UsbId> default_bridge_ids();

// What one device's discovery looks for.
struct UsbMatch {
  std::vector<UsbId> ids;         // taken when seen (with `serial`, only with that serial)
  std::vector<UsbId> bridge_ids;  // taken only when `serial` is set and matches
  std::string serial;             // the USB serial number (sysfs "serial"); "" = any
  std::filesystem::path sysfs_root = "/sys";  // parameters so tests can use a fake tree
  std::filesystem::path dev_root = "/dev";

  [[nodiscard]] bool may_take(UsbId id, std::string_view device_serial) const;
  // Whether a hotplug event for this ID could concern this device (serial not known yet).
  [[nodiscard]] bool concerns(UsbId id) const;
  [[nodiscard]] std::string describe() const;  // "usb:1546:01a5,1546:01a6 serial=ABC"
};

// A USB device and the tty on one of its interfaces.
struct UsbTty {
  std::string sysname;  // "1-1.2" (bus 1, port path 1.2)
  UsbId id;
  std::string serial;  // sysfs "serial"; empty when the device has none
  std::string tty;     // "ttyACM0", "ttyUSB1"
};

// Every USB device under <sysfs_root>/bus/usb/devices that has a tty, sorted by sysname.
// ENODEV when there is no USB at all (no such directory: a container, a CI runner).
[[nodiscard]] std::vector<UsbTty> list_usb_ttys(const std::filesystem::path& sysfs_root,
                                                std::error_code& ec);

// The device `match` takes, if one is plugged in: the first by sysname, so the choice is
// stable while nothing is plugged or unplugged.
[[nodiscard]] std::optional<UsbTty> find(const UsbMatch& match, std::error_code& ec);

// sysfs name of a USB device from libusb's bus number and port path: "1-1.2"; "usb1" for a
// root hub (no ports).
[[nodiscard]] std::string sysfs_name(int bus, std::span<const std::uint8_t> ports);

}  // namespace cavemap::drivers::usb
