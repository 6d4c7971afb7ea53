#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "cavemap/drivers/device_config.hpp"

using namespace cavemap;
using nlohmann::json;

namespace {

std::string error_of(const json& j) {
  try {
    protocol::ConfigNode n(j, "devices.sonar");
    (void)drivers::parse_device_config(n, "sonar", "raw");
  } catch (const protocol::ConfigError& e) {
    return e.what();
  }
  return "";
}

drivers::DeviceConfig parse(const json& j) {
  protocol::ConfigNode n(j, "devices.sonar");
  return drivers::parse_device_config(n, "sonar", "raw");
}

}  // namespace

TEST(DeviceConfig, DefaultsForASerialDevice) {
  const auto c = parse(json::object());
  EXPECT_TRUE(c.enabled);
  EXPECT_EQ(c.driver, "raw");
  EXPECT_EQ(c.serial.path, "/dev/cavemap/sonar");
  EXPECT_EQ(c.serial.baud, 115200u);
  EXPECT_EQ(c.describe_link(), "serial:/dev/cavemap/sonar@115200 8N1");
  ASSERT_TRUE(c.make_driver);
  EXPECT_EQ(c.make_driver()->name(), "raw");
}

TEST(DeviceConfig, FullSerialSettings) {
  const auto c = parse({{"path", "/dev/ttyUSB3"},
                        {"baud", 9600},
                        {"data_bits", 7},
                        {"parity", "even"},
                        {"stop_bits", 2},
                        {"flow_control", "hardware"}});
  EXPECT_EQ(c.describe_link(), "serial:/dev/ttyUSB3@9600 7E2 rtscts");
}

TEST(DeviceConfig, TcpLink) {
  const auto c = parse({{"link", "tcp"}, {"host", "localhost"}, {"port", 2947}});
  EXPECT_EQ(c.link, drivers::DeviceConfig::Link::tcp);
  EXPECT_EQ(c.describe_link(), "tcp:localhost:2947");
}

TEST(DeviceConfig, EveryErrorNamesTheKey) {
  EXPECT_EQ(error_of({{"baud", 115201}}),
            "devices.sonar.baud: 115201 is not a supported baud rate");
  // The list of known drivers grows with each family; it starts with "raw".
  EXPECT_EQ(error_of({{"driver", "magic"}})
                .rfind("devices.sonar.driver: \"magic\" is not a known driver (raw, ", 0),
            0u);
  EXPECT_EQ(error_of({{"parity", "mark"}}),
            "devices.sonar.parity: \"mark\" is not one of none, odd, even");
  EXPECT_EQ(error_of({{"data_bits", 9}}), "devices.sonar.data_bits: 9 is out of range (5..8)");
  EXPECT_EQ(error_of({{"stop_bits", 3}}), "devices.sonar.stop_bits: 3 is out of range (1..2)");
  EXPECT_EQ(error_of({{"path", ""}}), "devices.sonar.path: must not be empty");
  EXPECT_EQ(error_of({{"link", "tcp"}}), "devices.sonar.port: required when link is \"tcp\"");
  EXPECT_EQ(error_of({{"bogus", 1}}), "devices.sonar.bogus: unknown key");
  EXPECT_EQ(error_of({{"path", "/dev/x"}, {"host", "h"}}), "devices.sonar.host: unknown key");
  EXPECT_EQ(error_of({{"reopen_initial_ms", 500}, {"reopen_max_ms", 100}}),
            "devices.sonar.reopen_max_ms: 100 is out of range (500..600000)");
  EXPECT_EQ(error_of({{"silence_ms", 5}}),
            "devices.sonar.silence_ms: 5 is out of range (100..3600000)");
}

TEST(DeviceConfig, SupportedBaudRates) {
  for (unsigned b : {1200u, 4800u, 9600u, 38400u, 57600u, 115200u, 230400u, 921600u}) {
    EXPECT_TRUE(drivers::is_supported_baud(b)) << b;
  }
  for (unsigned b : {0u, 1u, 115201u, 250000u}) EXPECT_FALSE(drivers::is_supported_baud(b)) << b;
}
