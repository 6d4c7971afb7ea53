// The VideoRay drivers as the registry builds them: their keys, and may_send(), the safety
// rule in code (docs/protocols/videoray.md, "Safety"): Pro III never sends anything, Pro 4 sends
// only the zero-length CSR reads of its own node, and nothing at all in listen mode.

#include <gtest/gtest.h>

#include <random>

#include <nlohmann/json.hpp>

#include "cavemap/daemon/config.hpp"
#include "cavemap/drivers/driver_registry.hpp"
#include "cavemap/protocol/videoray/pro3.hpp"
#include "cavemap/protocol/videoray/pro4.hpp"

using namespace cavemap;
namespace p4 = cavemap::protocol::videoray::pro4;

namespace {

std::unique_ptr<drivers::DeviceDriver> make(const char* driver, const std::string& extra = "{}") {
  auto j = nlohmann::json::parse(extra);
  j["driver"] = driver;
  j["path"] = "/dev/null";
  protocol::ConfigNode node(j, "devices.rov");
  auto c = drivers::parse_device_config(node, "rov", "raw");
  return c.make_driver();
}

std::string config_error(const char* driver, const std::string& extra) {
  try {
    (void)make(driver, extra);
  } catch (const protocol::ConfigError& e) {
    return e.what();
  }
  return "(accepted)";
}

// Every frame a buggy driver might try: reads of every register and length, requests with a
// payload, device-specific requests, other nodes, replies, random bytes.
std::vector<protocol::ByteVector> candidate_frames() {
  std::vector<protocol::ByteVector> out;
  for (unsigned node : {0x00u, 0x01u, 0x02u, 0x41u, 0x81u, 0xFFu}) {
    for (unsigned flags = 0; flags <= 0xFF; flags += 3) {
      for (unsigned addr = 0; addr <= 0xFF; addr += 5) {
        for (std::size_t len : {0u, 1u, 7u}) {
          protocol::ByteVector b{0xFA,
                                 0xAF,
                                 static_cast<std::uint8_t>(node),
                                 static_cast<std::uint8_t>(flags),
                                 static_cast<std::uint8_t>(addr),
                                 static_cast<std::uint8_t>(len)};
          b.push_back(p4::xor_of(b));
          b.insert(b.end(), len, 0x00);
          b.push_back(p4::xor_of(b));
          out.push_back(std::move(b));
        }
      }
    }
  }
  std::mt19937 rng(7);
  for (int i = 0; i < 2000; ++i) {
    protocol::ByteVector b(static_cast<std::size_t>(rng() % 20));
    for (auto& x : b) x = static_cast<std::uint8_t>(rng());
    out.push_back(std::move(b));
  }
  out.push_back(protocol::parse_hex("23 31 00 00 00 00 00 00"));  // Pro III idle control
  out.push_back(protocol::parse_hex("28 31 02 96 00 00 02"));
  out.push_back(protocol::parse_hex("FA AF 01 02 00 07 51 00 00 00 00 00 00 00 00"));
  out.push_back({});
  return out;
}

}  // namespace

TEST(VideoRayDrivers, RegisteredWithTheirBaudRates) {
  const auto* pro3 = drivers::find_driver("videoray-pro3");
  const auto* pro4 = drivers::find_driver("videoray-pro4");
  ASSERT_NE(pro3, nullptr);
  ASSERT_NE(pro4, nullptr);
  EXPECT_EQ(pro3->default_baud, 9600u);
  EXPECT_EQ(pro4->default_baud, 115200u);
  EXPECT_EQ(make("videoray-pro3")->name(), "videoray-pro3");
  EXPECT_EQ(make("videoray-pro4")->name(), "videoray-pro4");
}

TEST(VideoRayDrivers, RovRoleDefaultsToPro3) {
  auto c = daemon::parse_config(R"({"devices":{"rov":{"path":"/dev/null"}}})");
  ASSERT_TRUE(c) << c.error();
  ASSERT_EQ(c->devices.size(), 1u);
  EXPECT_EQ(c->devices[0].driver, "videoray-pro3");
  EXPECT_EQ(c->devices[0].serial.baud, 9600u);
}

TEST(VideoRayDrivers, Pro3SendsNothingEver) {
  auto d = make("videoray-pro3");
  for (const auto& f : candidate_frames()) ASSERT_FALSE(d->may_send(f)) << protocol::hex_dump(f);
}

TEST(VideoRayDrivers, Pro4SendsExactlyTheReadsOfItsNode) {
  auto d = make("videoray-pro4");
  int admitted = 0;
  for (const auto& f : candidate_frames()) {
    const bool read = p4::is_csr_read(f, 1);
    ASSERT_EQ(d->may_send(f), read) << protocol::hex_dump(f);
    if (read) {
      ++admitted;
      ASSERT_EQ(f[5], 0);  // LENGTH 0: nothing is written
      ASSERT_EQ(f[2], 1);
    }
  }
  EXPECT_GT(admitted, 0);
  EXPECT_TRUE(d->may_send(p4::csr_read(1, 0x66, 8)->bytes()));
  EXPECT_TRUE(d->may_send(p4::csr_read(1, 0x7A, 2)->bytes()));
  EXPECT_FALSE(d->may_send(p4::csr_read(2, 0x66, 8)->bytes()));
  auto other = make("videoray-pro4", R"({"node": 2})");
  EXPECT_TRUE(other->may_send(p4::csr_read(2, 0x66, 8)->bytes()));
  EXPECT_FALSE(other->may_send(p4::csr_read(1, 0x66, 8)->bytes()));
}

TEST(VideoRayDrivers, CockpitSendsNothingEver) {
  const auto* cockpit = drivers::find_driver("videoray-cockpit");
  ASSERT_NE(cockpit, nullptr);
  EXPECT_EQ(cockpit->default_baud, 4800u);
  auto d = make("videoray-cockpit", R"({"declination_deg": -2, "silence_ms": 1000})");
  EXPECT_EQ(d->name(), "videoray-cockpit");
  for (const auto& f : candidate_frames()) ASSERT_FALSE(d->may_send(f)) << protocol::hex_dump(f);
  EXPECT_FALSE(d->may_send(protocol::as_bytes("$VRDPT,1.0,0.0*00\r\n")));
  EXPECT_NE(config_error("videoray-cockpit", R"({"water": "salt"})").find("devices.rov.water"),
            std::string::npos);  // Cockpit already converted depth: no density key
}

TEST(VideoRayDrivers, Pro4ListenModeSendsNothing) {
  auto d = make("videoray-pro4", R"({"mode": "listen"})");
  for (const auto& f : candidate_frames()) ASSERT_FALSE(d->may_send(f)) << protocol::hex_dump(f);
  EXPECT_FALSE(d->may_send(p4::csr_read(1, 0x66, 8)->bytes()));
}

TEST(VideoRayDrivers, KeysAreValidatedWithTheirPath) {
  EXPECT_NE(config_error("videoray-pro3", R"({"depth_mbar_per_count": 0})")
                .find("devices.rov.depth_mbar_per_count"),
            std::string::npos);
  EXPECT_NE(config_error("videoray-pro3", R"({"water": "brackish"})").find("devices.rov.water"),
            std::string::npos);
  EXPECT_NE(config_error("videoray-pro3", R"({"poll_interval_ms": 100})")
                .find("devices.rov.poll_interval_ms"),
            std::string::npos);  // a Pro 4 key on a Pro III: unknown
  EXPECT_NE(config_error("videoray-pro4", R"({"mode": "write"})").find("devices.rov.mode"),
            std::string::npos);
  EXPECT_NE(config_error("videoray-pro4", R"({"temperature_interval_ms": 50})")
                .find("shorter than poll_interval_ms"),
            std::string::npos);
  EXPECT_NE(config_error("videoray-pro4", R"({"heading_mirror": true})")
                .find("devices.rov.heading_mirror"),
            std::string::npos);  // a Pro III key on a Pro 4: unknown
  EXPECT_EQ(config_error("videoray-pro4", R"({"temperature_interval_ms": 0, "retries": 0,
      "reply_timeout_ms": 50, "poll_interval_ms": 200, "silence_ms": 1000, "node": 1,
      "heading_scale": "deg", "surface_pressure_mbar": 1010, "water": 1000,
      "declination_deg": null})"),
            "(accepted)");
  EXPECT_EQ(config_error("videoray-pro3", R"({"silence_ms": 500, "declination_deg": 1.5,
      "heading_mirror": true, "heading_offset_deg": 270, "depth_zero_count": 0,
      "depth_mbar_per_count": 10.05, "water": "salt", "max_depth_step_m": 1,
      "max_depth_rate_mps": 2, "max_heading_step_deg": 30, "max_turn_rate_dps": 180})"),
            "(accepted)");
}
