#include "cavemap/drivers/gps/gpsd_driver.hpp"

#include "cavemap/protocol/common/config_keys.hpp"
#include "cavemap/protocol/nmea/gpsd_json.hpp"

namespace cavemap::drivers::gps {
namespace {

const protocol::ConfigKeys<GpsdOptions>& gpsd_keys() {
  static const protocol::ConfigKeys<GpsdOptions> keys = {
      protocol::key("gpsd_device", &GpsdOptions::device),
      protocol::key("silence_ms", &GpsdOptions::silence, 100, 600'000),
  };
  return keys;
}

}  // namespace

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
  if (node.get_enum("link", DeviceConfig{}.link, kLinkNames) != DeviceConfig::Link::tcp) {
    node.fail("link",
              "the gpsd driver reads gpsd's socket: set \"link\": \"tcp\" and \"port\": 2947");
  }
  GpsdOptions o;
  read_keys(node, gpsd_keys(), o);
  return [o] { return std::make_unique<GpsdDriver>(o); };
}

protocol::KeyDefaults gpsd_driver_keys() {
  protocol::KeyDefaults out;
  add_defaults(out, "", gpsd_keys());
  return out;
}

}  // namespace cavemap::drivers::gps
