// cavemapd as a black box with a simulated VideoRay on a pseudo-terminal: the rov role's default
// driver, the Pro 4 polling driver, their counters in the API, and no write to the vehicle.

#include <gtest/gtest.h>

#include "cavemap/sim/rov/videoray_pro3_sim.hpp"
#include "cavemap/sim/rov/videoray_pro4_sim.hpp"
#include "daemon_process.hpp"

using namespace cavemap;
using namespace std::chrono_literals;

namespace {

// Polls the API's device list until `done(rov)` holds, running the simulator's loop meanwhile.
bool wait_rov(boost::asio::io_context& io, test::ApiTestClient& client,
              const std::function<bool(const nlohmann::json&)>& done, nlohmann::json& rov) {
  return test::run_until(
      io,
      [&] {
        test::run_for(io, 50ms);
        auto s = client.request({{"cmd", "devices"}}, "DEVICES");
        if (!s) return false;
        for (const auto& d : (*s)["devices"]) {
          if (d["name"] == "rov") rov = d;
        }
        return !rov.is_null() && done(rov);
      },
      15s);
}

}  // namespace

TEST(VideoRayDaemon, RovRoleDefaultsToThePassivePro3Driver) {
  test::DaemonProcess d;
  boost::asio::io_context io;
  sim::rov::VideoRayPro3Sim::Options o;
  o.pty = {d.dir() / "rov", 9600, 1 << 16};
  auto rov_sim = sim::rov::VideoRayPro3Sim::create(io, o, sim::rov::default_dive());
  ASSERT_TRUE(rov_sim);
  (*rov_sim)->start();
  ASSERT_TRUE(d.start({{"devices", {{"rov", {{"path", (d.dir() / "rov").string()}}}}}}))
      << d.error();
  auto client = d.connect();
  ASSERT_TRUE(client) << d.output();
  nlohmann::json rov;
  ASSERT_TRUE(wait_rov(
      io, *client,
      [](const nlohmann::json& r) { return r["state"] == "streaming" && r["records"] >= 20; }, rov))
      << rov.dump() << "\n"
      << d.output();
  EXPECT_EQ(rov["driver"], "videoray-pro3");
  EXPECT_EQ(rov["bytes_out"], 0);
  EXPECT_EQ(rov["writes_refused"], 0);
  EXPECT_TRUE((*rov_sim)->violations().empty()) << (*rov_sim)->violations().front();
  EXPECT_EQ(d.stop(), 0);
}

TEST(VideoRayDaemon, Pro4PollsReadOnlyAndReportsItsCounters) {
  test::DaemonProcess d;
  boost::asio::io_context io;
  sim::rov::VideoRayPro4Sim::Options o;
  o.pty = {d.dir() / "rov", 115200, 1 << 16};
  auto rov_sim = sim::rov::VideoRayPro4Sim::create(io, o, sim::rov::default_dive());
  ASSERT_TRUE(rov_sim);
  (*rov_sim)->start();
  ASSERT_TRUE(d.start({{"devices",
                        {{"rov",
                          {{"driver", "videoray-pro4"},
                           {"path", (d.dir() / "rov").string()},
                           {"poll_interval_ms", 50}}}}}}))
      << d.error();
  auto client = d.connect();
  ASSERT_TRUE(client) << d.output();
  nlohmann::json rov;
  ASSERT_TRUE(wait_rov(
      io, *client,
      [](const nlohmann::json& r) {
        return r["state"] == "streaming" && r["records"] >= 20 &&
               r["counters"].value("temperature_polls", 0) >= 1;
      },
      rov))
      << rov.dump() << "\n"
      << d.output();
  EXPECT_EQ(rov["driver"], "videoray-pro4");
  // Every record answers one poll; every poll is one 8-byte read the simulator accepted.
  const auto records = rov["records"].get<std::uint64_t>();
  const auto polls = rov["counters"]["attitude_polls"].get<std::uint64_t>() +
                     rov["counters"]["temperature_polls"].get<std::uint64_t>();
  EXPECT_GE(polls, records);
  // (bytes_out counts completed writes: the latest poll may still be on its way out.)
  const auto bytes_out = rov["bytes_out"].get<std::uint64_t>();
  EXPECT_LE(bytes_out, polls * 8);
  EXPECT_GE(bytes_out, (polls - 1) * 8);
  EXPECT_GE((*rov_sim)->reads(), records);
  EXPECT_EQ(rov["writes_refused"], 0);
  EXPECT_TRUE((*rov_sim)->violations().empty()) << (*rov_sim)->violations().front();
  EXPECT_EQ(d.stop(), 0);
}
