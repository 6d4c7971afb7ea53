// devices.sonar keys of the "seanet" driver (docs/config.md lists each with its default).

#include <algorithm>
#include <cmath>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "cavemap/drivers/sonar/seanet_driver.hpp"
#include "cavemap/protocol/common/config_keys.hpp"
#include "cavemap/protocol/seanet/options.hpp"

namespace cavemap::drivers::sonar {
namespace {

namespace seanet = protocol::seanet;

using protocol::ConfigKey;
using protocol::ConfigKeys;
using protocol::ConfigNode;
using protocol::custom;
using protocol::key;

// docs/protocols/seanet.md §4: a step is a whole number of 1/16 gradians (0.05625 degrees).
int read_step(ConfigNode& node, int fallback) {
  const double deg =
      node.get_double("step_deg", fallback * seanet::kDegreesPerBearingUnit,
                      seanet::kDegreesPerBearingUnit, 255 * seanet::kDegreesPerBearingUnit);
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

// A key whose two accepted values stand for a flag: bin_bits 8/4, head_command_bytes 82/66.
// `on_first`: whether the error names `on` first ("must be 8 or 4", "must be 66 or 82").
ConfigKey<seanet::HeadSettings> two_values(std::string_view name, bool seanet::HeadSettings::*flag,
                                           std::int64_t on, std::int64_t off, bool on_first) {
  return custom<seanet::HeadSettings>(
      name,
      [=](ConfigNode& node, seanet::HeadSettings& h) {
        const auto v = node.get_int(name, h.*flag ? on : off, std::min(on, off), std::max(on, off));
        if (v != on && v != off) {
          node.fail(name,
                    fmt::format("must be {} or {}", on_first ? on : off, on_first ? off : on));
        }
        h.*flag = v == on;
      },
      [=](const seanet::HeadSettings& h) { return nlohmann::json(h.*flag ? on : off); });
}

// What to scan, before the decoder's keys (the order of the checks).
const ConfigKeys<seanet::HeadSettings>& scan_keys() {
  using H = seanet::HeadSettings;
  static const ConfigKeys<H> keys = {
      key("range_m", &H::range_m, 0.1, 1638.0),
      custom<H>(
          "bins",
          [](ConfigNode& node, H& h) {
            if (node.has("bins") && node.has("resolution_m")) {
              node.fail("bins", "give either bins or resolution_m, not both");
            }
            if (node.has("bins")) {
              h.bins = static_cast<int>(node.get_int("bins", 0, 1, seanet::kMaxBinsDst));
            }
          },
          nullptr)
          .described_as("(from `resolution_m`)"),
      key("resolution_m", &H::resolution_m, 0.001, 100.0),
  };
  return keys;
}

// The head command's other settings.
const ConfigKeys<seanet::HeadSettings>& head_keys() {
  using H = seanet::HeadSettings;
  static const ConfigKeys<H> keys = {
      key("gain", &H::gain, 0.0, 1.0),
      key("ad_span_db", &H::ad_span_db, 0.0, 80.0),
      key("ad_low_db", &H::ad_low_db, 0.0, 80.0),
      key("continuous", &H::continuous),
      key("sector_left_deg", &H::left_limit_deg, -180.0, 180.0),
      key("sector_right_deg", &H::right_limit_deg, -180.0, 180.0),
      key("stare", &H::stare),
      custom<H>(
          "step_deg", [](ConfigNode& node, H& h) { h.step = read_step(node, h.step); },
          [](const H& h) { return nlohmann::json(h.step * seanet::kDegreesPerBearingUnit); }),
      two_values("bin_bits", &H::adc8, 8, 4, /*on_first=*/true),
      key("head_invert", &H::invert),
      key("scan_right", &H::scan_right),
      key("chan2", &H::chan2),
      key("frequency_khz", &H::frequency_hz, 100.0, 2000.0, 1e3),
      custom<H>(
          "slope",
          [](ConfigNode& node, H& h) {
            if (node.has("slope")) {
              h.slope = static_cast<std::uint16_t>(node.get_int("slope", 0, 0, 65535));
            }
          },
          nullptr)
          .described_as("100 on a DST, 125 otherwise"),
      two_values("head_command_bytes", &H::v3b_block, 82, 66, /*on_first=*/false),
  };
  return keys;
}

const ConfigKeys<SeanetOptions>& loop_keys() {
  using O = SeanetOptions;
  static const ConfigKeys<O> keys = {
      key("reboot_on_connect", &O::reboot_on_connect),
      custom<O>(
          "replies_per_request",
          [](ConfigNode& node, O& o) {
            const nlohmann::json* v = node.raw("replies_per_request");
            if (v == nullptr) return;
            if (v->is_string() && v->get<std::string>() == "auto") {
              o.replies_per_request = 0;
            } else if (v->is_number_integer() && (v->get<int>() == 1 || v->get<int>() == 2)) {
              o.replies_per_request = v->get<int>();
            } else {
              node.fail("replies_per_request",
                        fmt::format("expected 1, 2 or \"auto\", got {}", v->dump()));
            }
          },
          [](const O& o) {
            return o.replies_per_request == 0 ? nlohmann::json("auto")
                                              : nlohmann::json(o.replies_per_request);
          }),
      key("max_re_requests", &O::max_re_requests, 0, 100),
  };
  return keys;
}

const ConfigKeys<SeanetTimeouts>& timeout_keys() {
  using T = SeanetTimeouts;
  constexpr std::int64_t kHour = 3'600'000;
  static const ConfigKeys<T> keys = {
      key("listen_timeout_ms", &T::listen, std::int64_t{100}, kHour),
      key("reboot_settle_ms", &T::reboot_settle, 0, 60'000),
      key("reboot_timeout_ms", &T::reboot, std::int64_t{100}, kHour),
      key("version_resend_ms", &T::version_resend, std::int64_t{50}, kHour),
      key("version_timeout_ms", &T::version, std::int64_t{100}, kHour),
      key("bbuser_resend_ms", &T::bbuser_resend, std::int64_t{50}, kHour),
      key("bbuser_timeout_ms", &T::bbuser, std::int64_t{100}, kHour),
      key("head_command_timeout_ms", &T::head_command, std::int64_t{100}, kHour),
      key("reconfigure_wait_ms", &T::reconfigure, std::int64_t{50}, kHour),
      key("data_timeout_ms", &T::data, std::int64_t{50}, kHour),
      key("stare_data_timeout_ms", &T::stare_data, std::int64_t{50}, kHour),
      key("second_reply_gap_ms", &T::second_reply_gap, 0, 60'000),
      key("silence_ms", &T::silence, std::int64_t{100}, kHour),
      key("mot_err_interval_ms", &T::mot_err_interval, std::int64_t{0}, kHour),
  };
  return keys;
}

const ConfigKeys<SeanetOptions>& seanet_keys() {
  using O = SeanetOptions;
  static const ConfigKeys<O> keys = protocol::joined<O>({
      protocol::within(&O::head, scan_keys()),
      protocol::within(&O::decoder, seanet::decoder_keys()),
      protocol::within(&O::head, head_keys()),
      loop_keys(),
      protocol::within(&O::timeouts, timeout_keys()),
  });
  return keys;
}

}  // namespace

SeanetOptions read_seanet_options(ConfigNode& node) {
  SeanetOptions o;
  read_keys(node, seanet_keys(), o);
  {
    ConfigNode mounting = node.child("mounting");
    o.decoder.mounting = seanet::read_mounting(mounting);
  }
  seanet::HeadSettings& h = o.head;
  h.speed_of_sound_mps = o.decoder.speed_of_sound_mps;
  // The device's "baud" (validated with the line): the serial time of a scanline.
  o.baud = static_cast<unsigned>(node.get_int("baud", o.baud, 0, 100'000'000));
  if (o.baud == 0) o.baud = SeanetOptions{}.baud;

  // The head kind is known only after BBUser: the settings must work for either.
  for (const bool dst : {false, true}) {
    if (auto plan = seanet::plan_head_command(h, dst); !plan) {
      node.fail(h.continuous || h.stare ? "range_m" : "sector_left_deg", plan.error());
    }
  }
  return o;
}

protocol::KeyDefaults seanet_driver_keys() {
  protocol::KeyDefaults out;
  add_defaults(out, "", seanet_keys());
  add_defaults(out, "mounting.", seanet::mounting_keys());
  return out;
}

DriverFactory configure_seanet_driver(protocol::ConfigNode& node) {
  SeanetOptions o = read_seanet_options(node);
  return [o] { return std::make_unique<SeanetDriver>(o); };
}

}  // namespace cavemap::drivers::sonar
