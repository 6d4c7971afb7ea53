// cavemapd with the GPS on USB discovery and the Smart Tether on a simulated pty: the daemon
// runs where there is no USB (saying so once), and the tether's offsets reach the API status.

#include <gtest/gtest.h>

#include <signal.h>

#include <filesystem>

#include "cavemap/sim/smart_tether.hpp"
#include "daemon_process.hpp"
#include "test_support.hpp"
#include "trajectories.hpp"

using namespace cavemap;
using namespace std::chrono_literals;

namespace {

std::size_t occurrences(const std::string& text, const std::string& what) {
  std::size_t n = 0;
  for (auto p = text.find(what); p != std::string::npos; p = text.find(what, p + 1)) ++n;
  return n;
}

}  // namespace

TEST(GpsTetherDaemon, UsbDiscoveryWithoutUsbAndATetherOnAPty) {
  test::DaemonProcess d;
  // The tether simulator runs in this process; its loop turns while the test waits.
  boost::asio::io_context io;
  sim::SmartTetherOptions o;
  o.mode = sim::SmartTetherOptions::Mode::relative;
  o.link = d.dir() / "tether";
  auto tether = sim::SimSmartTether::create(io, o, test::anchored_boat(20.5, -87.2, 0.0),
                                            test::circling_rov(30.0, 5.0, 10.0, 60.0));
  ASSERT_TRUE(tether);
  (*tether)->start();
  const nlohmann::json config = {
      {"devices",
       {{"gps", {{"link", "usb"}}},
        {"tether", {{"path", (d.dir() / "tether").string()}, {"mode", "relative"}}}}}};
  ASSERT_TRUE(d.start(config)) << d.error();
  std::optional<test::ApiTestClient> client;
  ASSERT_TRUE(test::run_until(
      io,
      [&] {
        auto c = test::ApiTestClient::connect(d.port(), 100ms);
        if (c) client.emplace(std::move(*c));
        return client.has_value();
      },
      10s))
      << d.output();
  ASSERT_TRUE(client->read_json());  // greeting
  nlohmann::json tether_status;
  const bool streaming = test::run_until(
      io,
      [&] {
        auto s = client->request({{"cmd", "devices"}}, "DEVICES");
        if (!s) return false;
        for (const auto& dev : (*s)["devices"]) {
          if (dev["name"] == "tether") tether_status = dev;
          if (dev["name"] == "gps") {
            EXPECT_EQ(dev["state"], "absent") << dev.dump();
          }
        }
        return tether_status.value("state", "") == "streaming" &&
               tether_status.value("records", 0) >= 5;
      },
      15s);
  EXPECT_TRUE(streaming) << tether_status.dump() << "\n" << d.output();
  EXPECT_EQ(d.stop(), std::optional<int>(0)) << "a clean stop on SIGTERM\n" << d.output();
  const std::string log = d.output();
  if (!std::filesystem::exists("/sys/bus/usb/devices")) {
    EXPECT_EQ(occurrences(log, "no USB on this machine"), 1u) << log;
  } else {
    EXPECT_LE(occurrences(log, "no USB on this machine"), 1u) << log;
  }
}
