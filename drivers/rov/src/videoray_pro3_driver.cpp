// videoray-pro3: a passive listener on the Pro III's control-box link (docs/protocols/videoray.md,
// "Pro III", "Safety"). Every PC -> ROV packet of this protocol is a complete command (thrusters,
// lights, manipulator, camera), so this driver never transmits: may_send() refuses everything.

#include <fmt/format.h>

#include "cavemap/drivers/rov/videoray.hpp"
#include "cavemap/protocol/videoray/pro3.hpp"
#include "passive_rov_driver.hpp"

namespace cavemap::drivers::rov {
namespace {

namespace pro3 = protocol::videoray::pro3;

struct Pro3DriverOptions {
  protocol::videoray::Pro3Options decoder;
  std::chrono::milliseconds silence{2000};  // the reply timeout: the pilot's box polls steadily
};

class VideoRayPro3Driver final : public PassiveRovDriver {
 public:
  explicit VideoRayPro3Driver(Pro3DriverOptions options)
      : PassiveRovDriver("telemetry arriving (passive, never sends)", options.silence),
        decoder_options_(options.decoder) {}

  [[nodiscard]] std::string_view name() const override { return "videoray-pro3"; }
  [[nodiscard]] std::unique_ptr<protocol::Framer> make_framer() override {
    return pro3::make_framer();
  }
  [[nodiscard]] std::unique_ptr<protocol::FrameDecoder> make_decoder() override {
    return std::make_unique<pro3::Decoder>(decoder_options_, count_hook());
  }

 private:
  protocol::videoray::Pro3Options decoder_options_;
};

const protocol::ConfigKeys<Pro3DriverOptions>& pro3_driver_keys() {
  using O = Pro3DriverOptions;
  static const protocol::ConfigKeys<O> keys = protocol::joined<O>({
      protocol::within(&O::decoder, protocol::videoray::pro3_keys()),
      {protocol::key("silence_ms", &O::silence, 100, 3'600'000)},
  });
  return keys;
}

}  // namespace

DriverFactory configure_videoray_pro3(protocol::ConfigNode& node) {
  Pro3DriverOptions o;
  read_keys(node, pro3_driver_keys(), o);
  return [o] { return std::make_unique<VideoRayPro3Driver>(o); };
}

protocol::KeyDefaults videoray_pro3_keys() {
  protocol::KeyDefaults out;
  add_defaults(out, "", pro3_driver_keys());
  return out;
}

}  // namespace cavemap::drivers::rov
