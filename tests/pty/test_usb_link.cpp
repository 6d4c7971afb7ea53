// A GPS found by USB discovery ("link": "usb") against a fake sysfs tree whose tty nodes are
// simulated receivers on ptys: the sonar's FTDI is never taken, a u-blox that appears is opened
// at once when kicked (as the hotplug component does), unplugged it goes absent, and plugged
// back under another tty number it is found again.

#include <gtest/gtest.h>

#include "cavemap/sim/gps_receiver.hpp"
#include "device_harness.hpp"
#include "fake_sysfs.hpp"
#include "trajectories.hpp"

using namespace cavemap;
using namespace std::chrono_literals;
using protocol::DeviceState;

TEST(UsbLink, DiscoversTheReceiverAndFollowsItAcrossReplugs) {
  test::TempDir dir;
  test::FakeSysfs sys(dir / "sys");
  const auto dev = dir / "dev";
  std::filesystem::create_directories(dev);
  test::DeviceHarness h;

  // The sonar's FTDI, with a pty behind it that talks NMEA-like bytes: it must not be taken.
  sys.plug("1-1.3", "0403", "6001", "FT123", "ttyUSB0");
  sim::GpsReceiverOptions decoy;
  decoy.link = dev / "ttyUSB0";
  decoy.period = 500ms;
  auto sonar_port = sim::SimGpsReceiver::create(h.io, decoy, test::anchored_boat(1.0, 2.0, 0.0));
  ASSERT_TRUE(sonar_port);
  (*sonar_port)->start();

  const nlohmann::json section = {
      {"link", "usb"}, {"hunt_window_ms", 700}, {"reopen_initial_ms", 100}, {"reopen_max_ms", 400}};
  protocol::ConfigNode node(section, "devices.gps");
  h.config = drivers::parse_device_config(node, "gps", "nmea-gps");
  h.config.usb.sysfs_root = sys.root();
  h.config.usb.dev_root = dev;
  h.start_config();
  ASSERT_TRUE(h.wait_state(DeviceState::absent, 2s));
  test::run_for(h.io, 600ms);
  EXPECT_EQ(h.session->status().opens, 0u);  // never opened the FTDI
  EXPECT_NE(h.session->status().message.find("No such device"), std::string::npos)
      << h.session->status().message;

  // A u-blox 8 arrives as ttyACM0.
  sim::GpsReceiverOptions o;
  o.link = dev / "ttyACM0";
  o.baud = 9600;
  auto gps = sim::SimGpsReceiver::create(h.io, o, test::anchored_boat(20.5, -87.2, 0.0));
  ASSERT_TRUE(gps);
  (*gps)->start();
  sys.plug("1-1.2", "1546", "01a8", "", "ttyACM0");
  h.session->kick();  // what UsbHotplug does on the arrival
  ASSERT_TRUE(h.wait_state(DeviceState::streaming, 10s)) << h.session->status().message;
  EXPECT_NE(h.session->status().transport.find("ttyACM0"), std::string::npos);
  for (const auto& f : h.all<protocol::GnssFix>()) EXPECT_NEAR(*f.lat_deg, 20.5, 0.001);

  // Unplugged: the tty and the sysfs entry go.
  (*gps)->endpoint().hangup();
  sys.unplug("1-1.2");
  ASSERT_TRUE(h.wait_state(DeviceState::absent, 3s));

  // Plugged back into another port, now ttyACM1.
  ASSERT_FALSE((*gps)->endpoint().reappear());
  std::filesystem::remove(dev / "ttyACM0");
  std::filesystem::create_symlink((*gps)->endpoint().slave_name(), dev / "ttyACM1");
  sys.plug("1-1.4", "1546", "01a8", "", "ttyACM1");
  const auto fixes_before = h.count<protocol::GnssFix>();
  ASSERT_TRUE(h.wait([&] { return h.count<protocol::GnssFix>() > fixes_before + 2; }, 10s))
      << h.session->status().message;
  EXPECT_NE(h.session->status().transport.find("ttyACM1"), std::string::npos)
      << h.session->status().transport;
  EXPECT_EQ(h.session->status().reconnects, 1u);
}
