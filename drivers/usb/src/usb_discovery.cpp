#include "cavemap/drivers/usb/usb_discovery.hpp"

#include <algorithm>
#include <array>
#include <charconv>
#include <fstream>

#include <fmt/format.h>

namespace cavemap::drivers::usb {
namespace {

namespace fs = std::filesystem;

// docs/protocols/nmea-kcf.md, "USB GPS receivers", from gpsd's gpsd.rules.in.
constexpr std::array<UsbId, 9> kGpsIds = {{
    {0x1546, 0x01a5},  // u-blox 5
    {0x1546, 0x01a6},  // u-blox 6
    {0x1546, 0x01a7},  // u-blox 7
    {0x1546, 0x01a8},  // u-blox 8
    {0x1546, 0x01a9},  // u-blox 9 (C099-F9P)
    {0x0e8d, 0x3329},  // MediaTek (Holux M-1200E)
    {0x067b, 0xaaa0},  // PS-360 OEM
    {0x1163, 0x0100},  // DeLorme (Cypress M8)
    {0x1163, 0x0200},  // DeLorme LT-40 (Cypress M8)
}};
constexpr std::array<UsbId, 5> kBridgeIds = {{
    {0x0403, 0x6001},  // FTDI FT232
    {0x067b, 0x2303},  // Prolific PL2303: GlobalSat BU-353 / BU-353-S4
    {0x10c4, 0xea60},  // Silicon Labs CP210x (Holux m241, Wintec)
    {0x10c4, 0xea71},  // Silicon Labs
    {0x0557, 0x2008},  // ATEN UC-232A
}};

std::optional<std::uint16_t> parse_hex16(std::string_view s) {
  if (s.size() != 4) return std::nullopt;
  std::uint16_t v = 0;
  const auto [end, ec] = std::from_chars(s.data(), s.data() + s.size(), v, 16);
  if (ec != std::errc() || end != s.data() + s.size()) return std::nullopt;
  return v;
}

// A sysfs attribute, one line, without its newline; empty if absent.
std::string read_attribute(const fs::path& p) {
  std::ifstream in(p);
  std::string line;
  std::getline(in, line);
  while (!line.empty() && (line.back() == '\n' || line.back() == '\r' || line.back() == ' ')) {
    line.pop_back();
  }
  return line;
}

bool is_tty_name(const std::string& name) {
  return name.rfind("ttyUSB", 0) == 0 || name.rfind("ttyACM", 0) == 0;
}

// The tty under one interface: usb-serial drivers put ttyUSBn in the interface directory,
// cdc_acm puts ttyACMn in its tty/ subdirectory.
std::string tty_of_interface(const fs::path& interface) {
  std::vector<std::string> found;
  std::error_code ec;
  for (const fs::path& dir : {interface, interface / "tty"}) {
    for (fs::directory_iterator it(dir, ec), end; !ec && it != end; it.increment(ec)) {
      const std::string name = it->path().filename().string();
      if (is_tty_name(name)) found.push_back(name);
    }
  }
  std::sort(found.begin(), found.end());
  return found.empty() ? std::string() : found.front();
}

bool contains(const std::vector<UsbId>& ids, UsbId id) {
  return std::find(ids.begin(), ids.end(), id) != ids.end();
}

}  // namespace

std::optional<UsbId> parse_usb_id(std::string_view text) {
  const std::size_t colon = text.find(':');
  if (colon == std::string_view::npos) return std::nullopt;
  const auto v = parse_hex16(text.substr(0, colon));
  const auto p = parse_hex16(text.substr(colon + 1));
  if (!v || !p) return std::nullopt;
  return UsbId{*v, *p};
}

std::string to_string(UsbId id) {
  return fmt::format("{:04x}:{:04x}", id.vendor, id.product);
}

std::span<const UsbId> default_gps_ids() {
  return kGpsIds;
}
std::span<const UsbId> default_bridge_ids() {
  return kBridgeIds;
}

bool UsbMatch::may_take(UsbId id, std::string_view device_serial) const {
  if (!serial.empty()) {
    return device_serial == serial && (contains(ids, id) || contains(bridge_ids, id));
  }
  return contains(ids, id);
}

bool UsbMatch::concerns(UsbId id) const {
  return contains(ids, id) || (!serial.empty() && contains(bridge_ids, id));
}

std::string UsbMatch::describe() const {
  std::string s = "usb:";
  const std::vector<UsbId>& shown = ids.empty() ? bridge_ids : ids;
  for (std::size_t i = 0; i < shown.size() && i < 3; ++i) {
    s += (i == 0 ? "" : ",") + to_string(shown[i]);
  }
  if (shown.size() > 3) s += fmt::format(",+{}", shown.size() - 3);
  if (!serial.empty()) s += " serial=" + serial;
  return s;
}

std::vector<UsbTty> list_usb_ttys(const fs::path& sysfs_root, std::error_code& ec) {
  ec.clear();
  const fs::path devices = sysfs_root / "bus" / "usb" / "devices";
  std::vector<std::string> names;
  std::error_code it_ec;
  fs::directory_iterator it(devices, it_ec);
  if (it_ec) {
    ec = std::make_error_code(std::errc::no_such_device);
    return {};
  }
  for (fs::directory_iterator end; !it_ec && it != end; it.increment(it_ec)) {
    names.push_back(it->path().filename().string());
  }
  std::sort(names.begin(), names.end());
  std::vector<UsbTty> out;
  for (const std::string& name : names) {
    // Devices only: interfaces ("1-1.2:1.0") are looked at through their device, root hubs
    // ("usb1") have no tty.
    if (name.find(':') != std::string::npos || name.rfind("usb", 0) == 0) continue;
    const auto vendor = parse_hex16(read_attribute(devices / name / "idVendor"));
    const auto product = parse_hex16(read_attribute(devices / name / "idProduct"));
    if (!vendor || !product) continue;
    for (const std::string& other : names) {
      if (other.rfind(name + ":", 0) != 0) continue;
      const std::string tty = tty_of_interface(devices / other);
      if (tty.empty()) continue;
      out.push_back(
          UsbTty{name, UsbId{*vendor, *product}, read_attribute(devices / name / "serial"), tty});
      break;
    }
  }
  return out;
}

std::optional<UsbTty> find(const UsbMatch& match, std::error_code& ec) {
  for (UsbTty& t : list_usb_ttys(match.sysfs_root, ec)) {
    if (match.may_take(t.id, t.serial)) return std::move(t);
  }
  return std::nullopt;
}

std::string sysfs_name(int bus, std::span<const std::uint8_t> ports) {
  if (ports.empty()) return fmt::format("usb{}", bus);
  std::string s = fmt::format("{}-{}", bus, ports[0]);
  for (std::size_t i = 1; i < ports.size(); ++i) s += fmt::format(".{}", ports[i]);
  return s;
}

}  // namespace cavemap::drivers::usb
