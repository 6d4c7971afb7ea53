#include "cavemap/drivers/gps/gpsd_driver.hpp"

#include "cavemap/protocol/nmea/gpsd_json.hpp"

namespace cavemap::drivers::gps {

std::unique_ptr<protocol::Framer> GpsdDriver::make_framer() {
  return protocol::gpsd::make_framer();
}

std::unique_ptr<protocol::FrameDecoder> GpsdDriver::make_decoder() {
  return protocol::gpsd::make_decoder({options_.device});
}

void GpsdDriver::on_open(DriverContext& ctx) {
  had_fix_ = false;
  reported_ = false;
  const std::string_view watch = protocol::gpsd::kWatchRequest;
  ctx.send(protocol::ByteVector(watch.begin(), watch.end()));
  ctx.set_state(protocol::DeviceState::handshaking, "asked gpsd to WATCH; waiting for TPV");
}

void GpsdDriver::on_record(protocol::Record& record, DriverContext& ctx) {
  const auto* fix = std::get_if<protocol::GnssFix>(&record);
  if (fix == nullptr) return;
  if (!reported_ || fix->valid != had_fix_) {
    reported_ = true;
    had_fix_ = fix->valid;
    ctx.set_state(protocol::DeviceState::streaming,
                  fix->valid ? "TPV from gpsd, fix" : "TPV from gpsd, no fix");
  }
}

bool GpsdDriver::may_send(protocol::Bytes bytes) const {
  return protocol::as_chars(bytes) == protocol::gpsd::kWatchRequest;
}

DriverFactory configure_gpsd(protocol::ConfigNode& node) {
  if (node.get_choice("link", "serial", {"serial", "tcp", "usb"}) != "tcp") {
    node.fail("link",
              "the gpsd driver reads gpsd's socket: set \"link\": \"tcp\" and \"port\": 2947");
  }
  GpsdOptions o;
  o.device = node.get_string("gpsd_device", "");
  o.silence = std::chrono::milliseconds(node.get_int("silence_ms", 5000, 100, 600'000));
  return [o] { return std::make_unique<GpsdDriver>(o); };
}

}  // namespace cavemap::drivers::gps
