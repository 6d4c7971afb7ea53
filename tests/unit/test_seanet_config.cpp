// devices.sonar with the seanet driver: every key, its default, and an error naming the key for
// every bad value; the sample config's sonar section; the decoder options of `cavemap decode`.

#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "cavemap/daemon/config.hpp"
#include "cavemap/drivers/device_config.hpp"
#include "cavemap/drivers/sonar/seanet_driver.hpp"
#include "cavemap/protocol/seanet/options.hpp"
#include "cavemap/protocol/wire_formats.hpp"
#include "test_support.hpp"

using namespace cavemap;
using namespace std::chrono_literals;
using drivers::sonar::SeanetOptions;

namespace {

SeanetOptions options_of(const nlohmann::json& j) {
  protocol::ConfigNode n(j, "devices.sonar");
  SeanetOptions o = drivers::sonar::read_seanet_options(n);
  n.finish();
  return o;
}

std::string error_of(const nlohmann::json& j) {
  try {
    protocol::ConfigNode n(j, "devices.sonar");
    auto c = drivers::parse_device_config(n, "sonar", "seanet");
    (void)c;
    return "ok";
  } catch (const protocol::ConfigError& e) {
    return e.what();
  }
}

}  // namespace

TEST(SeanetConfig, DefaultsAreTheReferencesAndDocumented) {
  const SeanetOptions o = options_of(nlohmann::json::object());
  EXPECT_DOUBLE_EQ(o.head.range_m, 20.0);
  EXPECT_FALSE(o.head.bins.has_value());
  EXPECT_DOUBLE_EQ(o.head.resolution_m, 0.05);
  EXPECT_DOUBLE_EQ(o.head.speed_of_sound_mps, 1500.0);
  EXPECT_DOUBLE_EQ(o.decoder.speed_of_sound_mps, 1500.0);
  EXPECT_DOUBLE_EQ(o.head.gain, 0.4);
  EXPECT_TRUE(o.head.continuous);
  EXPECT_EQ(o.head.step, 16);
  EXPECT_TRUE(o.head.adc8);
  EXPECT_EQ(o.decoder.nibble_order, protocol::seanet::NibbleOrder::high_first);
  EXPECT_FALSE(o.head.invert);
  EXPECT_TRUE(o.head.v3b_block);
  EXPECT_TRUE(o.reboot_on_connect);
  EXPECT_EQ(o.replies_per_request, 0);
  EXPECT_EQ(o.max_re_requests, 3);
  EXPECT_EQ(o.timeouts.reboot, 30000ms);
  EXPECT_EQ(o.timeouts.version, 4000ms);
  EXPECT_EQ(o.timeouts.bbuser, 10000ms);
  EXPECT_EQ(o.timeouts.head_command, 10000ms);
  EXPECT_EQ(o.timeouts.data, 1000ms);
  EXPECT_EQ(o.timeouts.stare_data, 10000ms);
  EXPECT_EQ(o.timeouts.silence, 3000ms);
  EXPECT_EQ(o.decoder.mounting, protocol::SonarMounting{});
}

TEST(SeanetConfig, EveryKeyIsRead) {
  const nlohmann::json all = {{"range_m", 50},
                              {"bins", 794},
                              {"speed_of_sound_mps", 1480},
                              {"gain", 0.25},
                              {"ad_span_db", 40},
                              {"ad_low_db", 10},
                              {"continuous", false},
                              {"sector_left_deg", -80},
                              {"sector_right_deg", 80},
                              {"stare", false},
                              {"step_deg", 1.8},
                              {"bin_bits", 4},
                              {"nibble_order", "low_first"},
                              {"head_invert", true},
                              {"scan_right", false},
                              {"chan2", false},
                              {"frequency_khz", 325},
                              {"slope", 90},
                              {"head_command_bytes", 66},
                              {"reboot_on_connect", false},
                              {"replies_per_request", 2},
                              {"max_re_requests", 5},
                              {"baud", 57600},
                              {"listen_timeout_ms", 100},
                              {"reboot_settle_ms", 200},
                              {"reboot_timeout_ms", 300},
                              {"version_resend_ms", 400},
                              {"version_timeout_ms", 500},
                              {"bbuser_resend_ms", 600},
                              {"bbuser_timeout_ms", 700},
                              {"head_command_timeout_ms", 800},
                              {"reconfigure_wait_ms", 900},
                              {"data_timeout_ms", 1000},
                              {"stare_data_timeout_ms", 1100},
                              {"second_reply_gap_ms", 1200},
                              {"silence_ms", 1300},
                              {"mot_err_interval_ms", 1400},
                              {"mounting",
                               {{"orientation", "vertical_fore_aft"},
                                {"inverted", true},
                                {"offset_forward_m", 0.4},
                                {"offset_starboard_m", -0.1},
                                {"offset_down_m", 0.2},
                                {"bearing_offset_deg", -3.5}}}};
  const SeanetOptions o = options_of(all);  // finish(): no key is left unread
  EXPECT_DOUBLE_EQ(o.head.range_m, 50.0);
  EXPECT_EQ(o.head.bins, 794);
  EXPECT_DOUBLE_EQ(o.head.speed_of_sound_mps, 1480.0);
  EXPECT_DOUBLE_EQ(o.head.gain, 0.25);
  EXPECT_DOUBLE_EQ(o.head.ad_span_db, 40.0);
  EXPECT_DOUBLE_EQ(o.head.ad_low_db, 10.0);
  EXPECT_FALSE(o.head.continuous);
  EXPECT_DOUBLE_EQ(o.head.left_limit_deg, -80.0);
  EXPECT_DOUBLE_EQ(o.head.right_limit_deg, 80.0);
  EXPECT_EQ(o.head.step, 32);
  EXPECT_FALSE(o.head.adc8);
  EXPECT_EQ(o.decoder.nibble_order, protocol::seanet::NibbleOrder::low_first);
  EXPECT_TRUE(o.head.invert);
  EXPECT_FALSE(o.head.scan_right);
  EXPECT_FALSE(o.head.chan2);
  EXPECT_DOUBLE_EQ(o.head.frequency_hz, 325e3);
  EXPECT_EQ(o.head.slope, 90);
  EXPECT_FALSE(o.head.v3b_block);
  EXPECT_FALSE(o.reboot_on_connect);
  EXPECT_EQ(o.replies_per_request, 2);
  EXPECT_EQ(o.max_re_requests, 5);
  EXPECT_EQ(o.baud, 57600u);
  EXPECT_EQ(o.timeouts.listen, 100ms);
  EXPECT_EQ(o.timeouts.reboot_settle, 200ms);
  EXPECT_EQ(o.timeouts.reboot, 300ms);
  EXPECT_EQ(o.timeouts.version_resend, 400ms);
  EXPECT_EQ(o.timeouts.version, 500ms);
  EXPECT_EQ(o.timeouts.bbuser_resend, 600ms);
  EXPECT_EQ(o.timeouts.bbuser, 700ms);
  EXPECT_EQ(o.timeouts.head_command, 800ms);
  EXPECT_EQ(o.timeouts.reconfigure, 900ms);
  EXPECT_EQ(o.timeouts.data, 1000ms);
  EXPECT_EQ(o.timeouts.stare_data, 1100ms);
  EXPECT_EQ(o.timeouts.second_reply_gap, 1200ms);
  EXPECT_EQ(o.timeouts.silence, 1300ms);
  EXPECT_EQ(o.timeouts.mot_err_interval, 1400ms);
  EXPECT_EQ(o.decoder.mounting.orientation, protocol::SonarOrientation::vertical_fore_aft);
  EXPECT_TRUE(o.decoder.mounting.inverted);
  EXPECT_DOUBLE_EQ(o.decoder.mounting.offset_forward_m, 0.4);
  EXPECT_DOUBLE_EQ(o.decoder.mounting.offset_starboard_m, -0.1);
  EXPECT_DOUBLE_EQ(o.decoder.mounting.offset_down_m, 0.2);
  EXPECT_DOUBLE_EQ(o.decoder.mounting.bearing_offset_deg, -3.5);
}

TEST(SeanetConfig, BadValuesNameTheirKey) {
  EXPECT_EQ(error_of({{"bins", 400}, {"resolution_m", 0.1}}),
            "devices.sonar.bins: give either bins or resolution_m, not both");
  EXPECT_EQ(error_of({{"bins", 2000}}), "devices.sonar.bins: 2000 is out of range (1..1500)");
  EXPECT_EQ(error_of({{"range_m", 0}}), "devices.sonar.range_m: 0 is out of range (0.1..1638)");
  EXPECT_NE(error_of({{"step_deg", 1.0}})
                .find("devices.sonar.step_deg: 1 is not a multiple of "
                      "0.05625 degrees"),
            std::string::npos);
  EXPECT_EQ(error_of({{"bin_bits", 6}}), "devices.sonar.bin_bits: must be 8 or 4");
  EXPECT_EQ(error_of({{"replies_per_request", 3}}),
            "devices.sonar.replies_per_request: expected 1, 2 or \"auto\", got 3");
  EXPECT_EQ(error_of({{"replies_per_request", "often"}}),
            "devices.sonar.replies_per_request: expected 1, 2 or \"auto\", got \"often\"");
  EXPECT_EQ(error_of({{"head_command_bytes", 70}}),
            "devices.sonar.head_command_bytes: must be 66 or 82");
  EXPECT_EQ(error_of({{"nibble_order", "middle"}}),
            "devices.sonar.nibble_order: \"middle\" is not one of high_first, low_first");
  EXPECT_EQ(error_of({{"speed_of_sound_mps", 340}}),
            "devices.sonar.speed_of_sound_mps: 340 is out of range (1300..1700)");
  EXPECT_EQ(error_of({{"continuous", false}, {"sector_left_deg", 10}, {"sector_right_deg", 10}}),
            "devices.sonar.sector_left_deg: sector limits are equal: give a sector, or scan "
            "continuously");
  EXPECT_EQ(error_of({{"mounting", {{"orientation", "sideways"}}}}),
            "devices.sonar.mounting.orientation: \"sideways\" is not one of horizontal, "
            "vertical_athwartships, vertical_fore_aft");
  EXPECT_EQ(error_of({{"mounting", {{"offset_up_m", 1}}}}),
            "devices.sonar.mounting.offset_up_m: unknown key");
  EXPECT_EQ(error_of({{"mounting", 3}}),
            "devices.sonar.mounting: expected an object, got an "
            "integer");
  EXPECT_EQ(error_of({{"gain", 2}}), "devices.sonar.gain: 2 is out of range (0..1)");
  EXPECT_EQ(error_of({{"rnage_m", 20}}), "devices.sonar.rnage_m: unknown key");
}

TEST(SeanetConfig, SampleConfigSonarIsTheSeanetDriverWithItsDefaults) {
  auto c = daemon::load_config(test::source_dir() / "systemd/cavemapd.sample.json");
  ASSERT_TRUE(c) << c.error();
  ASSERT_FALSE(c->devices.empty());
  EXPECT_EQ(c->devices[0].name, "sonar");
  EXPECT_EQ(c->devices[0].driver, "seanet");
  auto d = c->devices[0].make_driver();
  auto* seanet = dynamic_cast<drivers::sonar::SeanetDriver*>(d.get());
  ASSERT_NE(seanet, nullptr);
  // Every key written in the sample is the default: the sample documents, it does not tune.
  const SeanetOptions defaults = options_of(nlohmann::json::object());
  const SeanetOptions& o = seanet->options();
  EXPECT_EQ(o.head.range_m, defaults.head.range_m);
  EXPECT_EQ(o.head.resolution_m, defaults.head.resolution_m);
  EXPECT_EQ(o.head.step, defaults.head.step);
  EXPECT_EQ(o.head.frequency_hz, defaults.head.frequency_hz);
  EXPECT_EQ(o.timeouts.reboot, defaults.timeouts.reboot);
  EXPECT_EQ(o.timeouts.silence, defaults.timeouts.silence);
  EXPECT_EQ(o.replies_per_request, defaults.replies_per_request);
  EXPECT_EQ(o.decoder.mounting, defaults.decoder.mounting);
  // The sonar role defaults to the seanet driver.
  auto empty = daemon::parse_config(R"({"devices":{"sonar":{}}})");
  ASSERT_TRUE(empty) << empty.error();
  EXPECT_EQ(empty->devices[0].driver, "seanet");
}

TEST(SeanetConfig, DecodeOptionsUseTheSameKeys) {
  for (const char* name : {"seanet", "seanet-v4log"}) {
    const protocol::WireFormat* f = protocol::find_wire_format(name);
    ASSERT_NE(f, nullptr) << name;
    const nlohmann::json good = {{"nibble_order", "low_first"},
                                 {"speed_of_sound_mps", 1450},
                                 {"mounting", {{"orientation", "vertical_athwartships"}}}};
    protocol::ConfigNode n(good, "options");
    EXPECT_NE(f->make(n), nullptr);
    EXPECT_NO_THROW(n.finish());
    const nlohmann::json bad = {{"range_m", 20}};  // a head setting: not a decoder option
    protocol::ConfigNode b(bad, "options");
    (void)f->make(b);
    EXPECT_THROW(b.finish(), protocol::ConfigError);
  }
}
