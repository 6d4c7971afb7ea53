#include "cavemap/drivers/gps/nmea_gps_driver.hpp"

#include <fmt/format.h>

#include "cavemap/protocol/common/config_keys.hpp"

namespace cavemap::drivers::gps {
namespace {

const protocol::ConfigKeys<NmeaGpsOptions>& nmea_gps_keys() {
  static const protocol::ConfigKeys<NmeaGpsOptions> keys = protocol::joined<NmeaGpsOptions>({
      protocol::within(&NmeaGpsOptions::hunt, hunt_keys()),
      {protocol::key("silence_ms", &NmeaGpsOptions::silence, 100, 600'000)},
  });
  return keys;
}

}  // namespace

void NmeaGpsDriver::on_open(DriverContext& ctx) {
  had_fix_ = false;
  reported_ = false;
  hunter_.on_open(ctx);
  if (!hunter_.hunting()) ctx.set_state(protocol::DeviceState::handshaking, "waiting for a fix");
}

void NmeaGpsDriver::on_record(protocol::Record& record, DriverContext& ctx) {
  const bool locked = hunter_.on_record(ctx);
  if (hunter_.hunting()) return;
  const auto* fix = std::get_if<protocol::GnssFix>(&record);
  const bool fix_changed = fix != nullptr && fix->valid != had_fix_;
  if (reported_ && !locked && !fix_changed) return;
  reported_ = true;
  if (fix_changed) {
    had_fix_ = fix->valid;
    if (!fix->valid) ctx.count("fix_lost");
  }
  ctx.set_state(protocol::DeviceState::streaming,
                had_fix_ && fix != nullptr
                    ? fmt::format("fix ({} {})", fix->sentence, fix->talker)
                    : std::string(had_fix_ ? "NMEA arriving, fix" : "NMEA arriving, no fix"));
}

const protocol::ConfigKeys<BaudHunter::Options>& hunt_keys() {
  using O = BaudHunter::Options;
  static const protocol::ConfigKeys<O> keys = {
      protocol::key("hunt_baud", &O::enabled),
      protocol::key("hunt_window_ms", &O::window, 200, 60'000),
  };
  return keys;
}

void read_hunt_start(protocol::ConfigNode& node, BaudHunter::Options& o) {
  // The device's own "baud" key (validated with the line, docs/config.md's common keys), left
  // out of the hunt's table: the hunt starts where the line does.
  o.initial = static_cast<unsigned>(node.get_int("baud", o.initial, 0, 100'000'000));
}

DriverFactory configure_nmea_gps(protocol::ConfigNode& node) {
  NmeaGpsOptions o;
  read_keys(node, nmea_gps_keys(), o);
  read_hunt_start(node, o.hunt);
  return [o] { return std::make_unique<NmeaGpsDriver>(o); };
}

protocol::KeyDefaults nmea_gps_driver_keys() {
  protocol::KeyDefaults out;
  add_defaults(out, "", nmea_gps_keys());
  return out;
}

}  // namespace cavemap::drivers::gps
