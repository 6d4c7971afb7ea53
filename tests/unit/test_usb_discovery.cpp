// USB discovery without USB: the ID table, the rules that keep generic bridges out, the sysfs
// walk to the tty (against a fake tree), the "usb" link in the device config, and which devices
// a hotplug event concerns.

#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "cavemap/daemon/usb_hotplug.hpp"
#include "cavemap/drivers/device_config.hpp"
#include "cavemap/drivers/usb/hotplug_monitor.hpp"
#include "cavemap/drivers/usb/usb_discovery.hpp"
#include "fake_sysfs.hpp"
#include "test_support.hpp"

using namespace cavemap;
using namespace cavemap::drivers::usb;

namespace {

const UsbId kUblox8{0x1546, 0x01a8};
const UsbId kFtdi{0x0403, 0x6001};
const UsbId kPl2303{0x067b, 0x2303};

drivers::DeviceConfig parse(const std::string& role, const nlohmann::json& j) {
  protocol::ConfigNode node(j, "devices." + role);
  return drivers::parse_device_config(node, role, role == "gps" ? "nmea-gps" : "kcf-tether");
}
std::string parse_error(const std::string& role, const nlohmann::json& j) {
  try {
    parse(role, j);
  } catch (const protocol::ConfigError& e) {
    return e.what();
  }
  return "";
}

}  // namespace

TEST(UsbIds, ParseAndPrint) {
  EXPECT_EQ(parse_usb_id("1546:01A8"), kUblox8);
  EXPECT_EQ(to_string(kUblox8), "1546:01a8");
  for (const char* bad : {"", "1546", "1546:1a8", "15460:01a8", "1546:01ag", "1546-01a8", ":"}) {
    EXPECT_FALSE(parse_usb_id(bad)) << bad;
  }
}

TEST(UsbIds, DefaultTablesSeparateReceiversFromBridges) {
  const auto gps = default_gps_ids();
  const auto bridges = default_bridge_ids();
  EXPECT_NE(std::find(gps.begin(), gps.end(), kUblox8), gps.end());
  EXPECT_EQ(std::find(gps.begin(), gps.end(), kFtdi), gps.end());
  EXPECT_EQ(std::find(gps.begin(), gps.end(), kPl2303), gps.end());
  EXPECT_NE(std::find(bridges.begin(), bridges.end(), kPl2303), bridges.end());    // the BU-353
  EXPECT_EQ(std::find(gps.begin(), gps.end(), UsbId{0x091e, 0x0003}), gps.end());  // Garmin binary
}

TEST(UsbMatch, BridgesOnlyWithTheirSerialNumber) {
  UsbMatch m;
  m.ids.assign(default_gps_ids().begin(), default_gps_ids().end());
  m.bridge_ids.assign(default_bridge_ids().begin(), default_bridge_ids().end());
  EXPECT_TRUE(m.may_take(kUblox8, ""));
  EXPECT_TRUE(m.may_take(kUblox8, "anything"));
  EXPECT_FALSE(m.may_take(kFtdi, "FT123"));  // the sonar's adapter is never taken
  EXPECT_TRUE(m.concerns(kUblox8));
  EXPECT_FALSE(m.concerns(kFtdi));
  m.serial = "BU353";
  EXPECT_TRUE(m.may_take(kPl2303, "BU353"));
  EXPECT_FALSE(m.may_take(kPl2303, "OTHER"));
  EXPECT_FALSE(m.may_take(kUblox8, "OTHER"));  // with a serial, only that serial
  EXPECT_TRUE(m.concerns(kPl2303));
  EXPECT_EQ(m.describe(), "usb:1546:01a5,1546:01a6,1546:01a7,+6 serial=BU353");
}

TEST(UsbSysfs, FindsTheTtyOfEachKindOfDriver) {
  test::TempDir dir;
  test::FakeSysfs sys(dir.path());
  sys.plug("usb1", "1d6b", "0002", "", "");               // root hub
  sys.plug("1-1", "05e3", "0610", "", "");                // a hub: no tty
  sys.plug("1-1.3", "0403", "6001", "FT123", "ttyUSB0");  // the sonar's FTDI
  sys.plug("1-1.2", "1546", "01a8", "", "ttyACM0");       // u-blox 8, cdc_acm
  sys.plug("2-1", "067b", "2303", "BU353", "ttyUSB1");    // BU-353-S4 behind a PL2303
  std::error_code ec;
  const auto all = list_usb_ttys(sys.root(), ec);
  ASSERT_FALSE(ec) << ec.message();
  ASSERT_EQ(all.size(), 3u);
  EXPECT_EQ(all[0].sysname, "1-1.2");
  EXPECT_EQ(all[0].tty, "ttyACM0");
  EXPECT_EQ(all[0].id, kUblox8);
  EXPECT_EQ(all[0].serial, "");
  EXPECT_EQ(all[1].sysname, "1-1.3");
  EXPECT_EQ(all[1].tty, "ttyUSB0");
  EXPECT_EQ(all[1].serial, "FT123");
  EXPECT_EQ(all[2].tty, "ttyUSB1");

  UsbMatch gps;
  gps.sysfs_root = sys.root();
  gps.ids.assign(default_gps_ids().begin(), default_gps_ids().end());
  gps.bridge_ids.assign(default_bridge_ids().begin(), default_bridge_ids().end());
  EXPECT_EQ(find(gps, ec)->tty, "ttyACM0");
  sys.unplug("1-1.2");
  EXPECT_FALSE(find(gps, ec));  // the FTDI and the PL2303 are not taken without a serial
  EXPECT_FALSE(ec);
  gps.serial = "BU353";
  EXPECT_EQ(find(gps, ec)->tty, "ttyUSB1");
}

TEST(UsbSysfs, NoUsbAtAllIsNoSuchDevice) {
  test::TempDir dir;
  std::error_code ec;
  EXPECT_TRUE(list_usb_ttys(dir.path() / "nothing", ec).empty());
  EXPECT_EQ(ec, std::make_error_code(std::errc::no_such_device));
}

TEST(UsbSysfs, MalformedAttributesAreSkipped) {
  test::TempDir dir;
  test::FakeSysfs sys(dir.path());
  sys.plug("1-1", "15x6", "01a8", "", "ttyACM0");
  sys.plug("1-2", "1546", "", "", "ttyACM1");
  std::error_code ec;
  EXPECT_TRUE(list_usb_ttys(sys.root(), ec).empty());
}

TEST(UsbSysfs, SysfsNameFromBusAndPorts) {
  const std::uint8_t ports[] = {1, 2, 4};
  EXPECT_EQ(sysfs_name(1, ports), "1-1.2.4");
  EXPECT_EQ(sysfs_name(3, std::span<const std::uint8_t>()), "usb3");
}

TEST(UsbLinkConfig, DefaultsAndErrors) {
  const auto gps = parse("gps", {{"link", "usb"}});
  EXPECT_EQ(gps.link, drivers::DeviceConfig::Link::usb);
  EXPECT_EQ(gps.usb.ids.size(), default_gps_ids().size());
  EXPECT_EQ(gps.describe_link(), "usb:1546:01a5,1546:01a6,1546:01a7,+6@4800");
  const auto tether = parse("tether", {{"link", "usb"}, {"usb_serial", "KCF1"}, {"baud", 9600}});
  EXPECT_TRUE(tether.usb.ids.empty());  // no GPS IDs for the tether: it would take the GPS
  EXPECT_EQ(tether.usb.serial, "KCF1");
  EXPECT_EQ(tether.serial.baud, 9600u);
  const auto custom = parse("gps", {{"link", "usb"}, {"usb_ids", {"1234:abcd"}}});
  ASSERT_EQ(custom.usb.ids.size(), 1u);
  EXPECT_EQ(custom.usb.ids[0], (UsbId{0x1234, 0xabcd}));

  EXPECT_EQ(parse_error("tether", {{"link", "usb"}}),
            "devices.tether.usb_serial: required: with no usb_ids, only a serial number can pick "
            "the device");
  EXPECT_EQ(parse_error("gps", {{"link", "usb"}, {"usb_ids", {"nope"}}}),
            "devices.gps.usb_ids: \"nope\" is not a \"vvvv:pppp\" USB ID");
  EXPECT_EQ(parse_error("gps", {{"link", "usb"}, {"usb_ids", "1546:01a8"}}),
            "devices.gps.usb_ids: expected an array of \"vvvv:pppp\" strings");
  EXPECT_EQ(parse_error("gps", {{"link", "usb"}, {"path", "/dev/ttyACM0"}}),
            "devices.gps.path: not used with \"link\": \"usb\" (the tty is found by USB ID)");
  EXPECT_EQ(parse_error("gps", {{"link", "bluetooth"}}),
            "devices.gps.link: \"bluetooth\" is not one of serial, tcp, usb");
}

TEST(UsbHotplugRouting, ArrivalsConcernOnlyMatchingUsbDevices) {
  std::vector<drivers::DeviceConfig> devices;
  devices.push_back(parse("gps", {{"link", "usb"}}));
  devices.push_back(parse("tether", {{"link", "usb"}, {"usb_serial", "KCF1"}}));
  devices.push_back(parse("sonar", {{"driver", "raw"}, {"path", "/dev/cavemap/sonar"}}));
  using daemon::UsbHotplug;
  EXPECT_EQ(UsbHotplug::concerned(devices, kUblox8), (std::vector<std::string>{"gps"}));
  EXPECT_EQ(UsbHotplug::concerned(devices, kFtdi), (std::vector<std::string>{"tether"}));
  EXPECT_TRUE(UsbHotplug::concerned(devices, UsbId{0x046d, 0xc52b}).empty());  // a mouse
}

TEST(UsbHotplugMonitor, StartsWhereLibusbCanOrSaysWhyNot) {
  // In a container or CI there is no usbfs: libusb cannot start, and the reason is given. On a
  // machine with USB the monitor runs and stops cleanly.
  auto m = HotplugMonitor::start([](const HotplugEvent&) {});
  if (!m) {
    EXPECT_FALSE(m.error().empty());
    GTEST_SKIP() << "no libusb hotplug here: " << m.error();
  }
  EXPECT_EQ((*m)->events(), 0u);
  m->reset();
}
