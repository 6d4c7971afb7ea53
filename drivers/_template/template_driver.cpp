#include "template_driver.hpp"

#include "cavemap/drivers/raw_driver.hpp"
#include "cavemap/protocol/common/config_keys.hpp"

namespace cavemap::drivers::template_driver {

// A real driver returns its own wire format's framer and decoder here.
std::unique_ptr<protocol::Framer> TemplateDriver::make_framer() {
  return make_chunk_framer();
}
std::unique_ptr<protocol::FrameDecoder> TemplateDriver::make_decoder() {
  return make_null_decoder();
}

void TemplateDriver::on_open(DriverContext& ctx) {
  // Start a handshake or polling here: ctx.send(...), ctx.start_timer(...).
  ctx.set_state(protocol::DeviceState::streaming, "listening");
}

void TemplateDriver::on_record(protocol::Record& /*record*/, DriverContext& /*ctx*/) {
  // React to decoded records: advance the handshake, amend the record before it is published.
}

void TemplateDriver::on_timer(int /*id*/, DriverContext& /*ctx*/) {
  // Timeouts of the handshake, the next poll, re-requests.
}

void TemplateDriver::on_silent(DriverContext& /*ctx*/) {
  // The device stopped talking: restart the handshake, or just wait.
}

namespace {

// One entry a key: its name, the field it fills and its range; the default is the field's.
const protocol::ConfigKeys<Options>& option_keys() {
  static const protocol::ConfigKeys<Options> keys = {
      protocol::key("silence_ms", &Options::silence, 100, 600'000),
  };
  return keys;
}

}  // namespace

DriverFactory configure(protocol::ConfigNode& node) {
  Options o;
  read_keys(node, option_keys(), o);
  return [o] { return std::make_unique<TemplateDriver>(o); };
}

protocol::KeyDefaults keys() {
  protocol::KeyDefaults out;
  add_defaults(out, "", option_keys());
  return out;
}

}  // namespace cavemap::drivers::template_driver
