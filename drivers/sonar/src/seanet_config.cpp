// devices.sonar keys of the "seanet" driver (docs/config.md lists each with its default).

#include <cmath>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "cavemap/drivers/sonar/seanet_driver.hpp"
#include "cavemap/protocol/seanet/options.hpp"

namespace cavemap::drivers::sonar {
namespace {

namespace seanet = protocol::seanet;

milliseconds read_ms(protocol::ConfigNode& node, std::string_view key, milliseconds fallback,
                     std::int64_t min_ms, std::int64_t max_ms) {
  return milliseconds(node.get_int(key, fallback.count(), min_ms, max_ms));
}

int read_replies_per_request(protocol::ConfigNode& node) {
  const nlohmann::json* v = node.raw("replies_per_request");
  if (v == nullptr) return 0;
  if (v->is_string() && v->get<std::string>() == "auto") return 0;
  if (v->is_number_integer() && (v->get<int>() == 1 || v->get<int>() == 2)) return v->get<int>();
  node.fail("replies_per_request", fmt::format("expected 1, 2 or \"auto\", got {}", v->dump()));
}

// docs/protocols/seanet.md §4: a step is a whole number of 1/16 gradians (0.05625 degrees).
int read_step(protocol::ConfigNode& node) {
  const double deg = node.get_double("step_deg", 0.9, seanet::kDegreesPerBearingUnit,
                                     255 * seanet::kDegreesPerBearingUnit);
  const double units = deg / seanet::kDegreesPerBearingUnit;
  const long rounded = std::lround(units);
  if (std::fabs(units - static_cast<double>(rounded)) > 1e-3) {
    node.fail("step_deg",
              fmt::format("{} is not a multiple of 0.05625 degrees (1/16 gradian); the usual "
                          "steps are 0.225, 0.45, 0.9, 1.8 and 3.6",
                          deg));
  }
  return static_cast<int>(rounded);
}

}  // namespace

SeanetOptions read_seanet_options(protocol::ConfigNode& node) {
  SeanetOptions o;
  seanet::HeadSettings& h = o.head;
  h.range_m = node.get_double("range_m", h.range_m, 0.1, 1638.0);
  if (node.has("bins") && node.has("resolution_m")) {
    node.fail("bins", "give either bins or resolution_m, not both");
  }
  if (node.has("bins")) {
    h.bins = static_cast<int>(node.get_int("bins", 0, 1, seanet::kMaxBinsDst));
  }
  h.resolution_m = node.get_double("resolution_m", h.resolution_m, 0.001, 100.0);
  o.decoder = seanet::read_decoder_options(node);
  h.speed_of_sound_mps = o.decoder.speed_of_sound_mps;
  h.gain = node.get_double("gain", h.gain, 0.0, 1.0);
  h.ad_span_db = node.get_double("ad_span_db", h.ad_span_db, 0.0, 80.0);
  h.ad_low_db = node.get_double("ad_low_db", h.ad_low_db, 0.0, 80.0);
  h.continuous = node.get_bool("continuous", h.continuous);
  h.left_limit_deg = node.get_double("sector_left_deg", h.left_limit_deg, -180.0, 180.0);
  h.right_limit_deg = node.get_double("sector_right_deg", h.right_limit_deg, -180.0, 180.0);
  h.stare = node.get_bool("stare", h.stare);
  h.step = read_step(node);
  const auto bits = node.get_int("bin_bits", 8, 4, 8);
  if (bits != 4 && bits != 8) node.fail("bin_bits", "must be 8 or 4");
  h.adc8 = bits == 8;
  h.invert = node.get_bool("head_invert", h.invert);
  h.scan_right = node.get_bool("scan_right", h.scan_right);
  h.chan2 = node.get_bool("chan2", h.chan2);
  h.frequency_hz = node.get_double("frequency_khz", h.frequency_hz / 1e3, 100.0, 2000.0) * 1e3;
  if (node.has("slope")) h.slope = static_cast<std::uint16_t>(node.get_int("slope", 0, 0, 65535));
  const auto bytes = node.get_int("head_command_bytes", 82, 66, 82);
  if (bytes != 66 && bytes != 82) node.fail("head_command_bytes", "must be 66 or 82");
  h.v3b_block = bytes == 82;

  o.reboot_on_connect = node.get_bool("reboot_on_connect", o.reboot_on_connect);
  o.replies_per_request = read_replies_per_request(node);
  o.max_re_requests = static_cast<int>(node.get_int("max_re_requests", o.max_re_requests, 0, 100));
  o.baud = static_cast<unsigned>(node.get_int("baud", 115200, 0, 100'000'000));
  if (o.baud == 0) o.baud = 115200;

  SeanetTimeouts& t = o.timeouts;
  constexpr std::int64_t kHour = 3'600'000;
  t.listen = read_ms(node, "listen_timeout_ms", t.listen, 100, kHour);
  t.reboot_settle = read_ms(node, "reboot_settle_ms", t.reboot_settle, 0, 60'000);
  t.reboot = read_ms(node, "reboot_timeout_ms", t.reboot, 100, kHour);
  t.version_resend = read_ms(node, "version_resend_ms", t.version_resend, 50, kHour);
  t.version = read_ms(node, "version_timeout_ms", t.version, 100, kHour);
  t.bbuser_resend = read_ms(node, "bbuser_resend_ms", t.bbuser_resend, 50, kHour);
  t.bbuser = read_ms(node, "bbuser_timeout_ms", t.bbuser, 100, kHour);
  t.head_command = read_ms(node, "head_command_timeout_ms", t.head_command, 100, kHour);
  t.reconfigure = read_ms(node, "reconfigure_wait_ms", t.reconfigure, 50, kHour);
  t.data = read_ms(node, "data_timeout_ms", t.data, 50, kHour);
  t.stare_data = read_ms(node, "stare_data_timeout_ms", t.stare_data, 50, kHour);
  t.second_reply_gap = read_ms(node, "second_reply_gap_ms", t.second_reply_gap, 0, 60'000);
  t.silence = read_ms(node, "silence_ms", t.silence, 100, kHour);
  t.mot_err_interval = read_ms(node, "mot_err_interval_ms", t.mot_err_interval, 0, kHour);

  // The head kind is known only after BBUser: the settings must work for either.
  for (const bool dst : {false, true}) {
    if (auto plan = seanet::plan_head_command(h, dst); !plan) {
      node.fail(h.continuous || h.stare ? "range_m" : "sector_left_deg", plan.error());
    }
  }
  return o;
}

DriverFactory configure_seanet_driver(protocol::ConfigNode& node) {
  SeanetOptions o = read_seanet_options(node);
  return [o] { return std::make_unique<SeanetDriver>(o); };
}

}  // namespace cavemap::drivers::sonar
