#include "cavemap/drivers/gps/nmea_gps_driver.hpp"

#include <fmt/format.h>

#include "cavemap/protocol/nmea/decoder.hpp"
#include "cavemap/protocol/nmea/framer.hpp"

namespace cavemap::drivers::gps {

std::unique_ptr<protocol::Framer> NmeaGpsDriver::make_framer() {
  return hunter_.watch(protocol::nmea::make_framer());
}

std::unique_ptr<protocol::FrameDecoder> NmeaGpsDriver::make_decoder() {
  return protocol::nmea::make_decoder();
}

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

BaudHunter::Options read_hunt_options(protocol::ConfigNode& node, unsigned default_baud) {
  BaudHunter::Options o;
  o.enabled = node.get_bool("hunt_baud", true);
  // The common "baud" key (already validated by the device config) is where the hunt starts.
  o.initial = static_cast<unsigned>(node.get_int("baud", default_baud, 0, 100'000'000));
  o.window = std::chrono::milliseconds(node.get_int("hunt_window_ms", 2500, 200, 60'000));
  return o;
}

DriverFactory configure_nmea_gps(protocol::ConfigNode& node) {
  NmeaGpsOptions o;
  o.hunt = read_hunt_options(node, 4800);
  o.silence = std::chrono::milliseconds(node.get_int("silence_ms", 3000, 100, 600'000));
  return [o] { return std::make_unique<NmeaGpsDriver>(o); };
}

}  // namespace cavemap::drivers::gps
