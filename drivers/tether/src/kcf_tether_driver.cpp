#include "cavemap/drivers/tether/kcf_tether_driver.hpp"

#include "cavemap/drivers/gps/nmea_gps_driver.hpp"
#include "cavemap/protocol/common/config_keys.hpp"

namespace cavemap::drivers::tether {
namespace {

constexpr EnumNames<TetherMode, 2> kTetherModeNames{{{
    {TetherMode::absolute, "absolute"},
    {TetherMode::relative, "relative"},
}}};

const protocol::ConfigKeys<KcfTetherOptions>& kcf_keys() {
  using O = KcfTetherOptions;
  static const protocol::ConfigKeys<O> keys = protocol::joined<O>({
      {protocol::key("mode", &O::mode, kTetherModeNames)},
      protocol::within(&O::hunt, gps::hunt_keys()),
      {protocol::key("silence_ms", &O::silence, 100, 600'000)},
  });
  return keys;
}

}  // namespace

void KcfTetherDriver::on_open(DriverContext& ctx) {
  streaming_ = false;
  hunter_.on_open(ctx);
  if (!hunter_.hunting()) {
    ctx.set_state(protocol::DeviceState::handshaking,
                  mode_ == TetherMode::absolute ? "waiting for KCF's GGA" : "waiting for $PKCFR");
  }
}

bool KcfTetherDriver::expected(const protocol::Record& record) const {
  return mode_ == TetherMode::absolute ? std::holds_alternative<protocol::GnssFix>(record)
                                       : std::holds_alternative<protocol::TetherOffset>(record);
}

void KcfTetherDriver::on_record(protocol::Record& record, DriverContext& ctx) {
  const bool locked = hunter_.on_record(ctx);
  const bool is_position = std::holds_alternative<protocol::GnssFix>(record) ||
                           std::holds_alternative<protocol::TetherOffset>(record);
  if (is_position && !expected(record)) {
    ctx.count("other_mode_records");
    if (!warned_other_mode_) {
      warned_other_mode_ = true;
      ctx.log().warn("tether mode is {} but {} arrives: check devices.tether.mode",
                     mode_ == TetherMode::absolute ? "absolute" : "relative",
                     mode_ == TetherMode::absolute ? "$PKCFR" : "a GGA fix");
    }
  }
  if (hunter_.hunting() || !expected(record)) return;
  if (!streaming_ || locked) {
    streaming_ = true;
    ctx.set_state(protocol::DeviceState::streaming, mode_ == TetherMode::absolute
                                                        ? "ROV position (KCF GGA) arriving"
                                                        : "tether offsets ($PKCFR) arriving");
  }
}

DriverFactory configure_kcf_tether(protocol::ConfigNode& node) {
  KcfTetherOptions o;
  read_keys(node, kcf_keys(), o);
  gps::read_hunt_start(node, o.hunt);
  return [o] { return std::make_unique<KcfTetherDriver>(o); };
}

protocol::KeyDefaults kcf_tether_driver_keys() {
  protocol::KeyDefaults out;
  add_defaults(out, "", kcf_keys());
  return out;
}

}  // namespace cavemap::drivers::tether
