#pragma once
// The KCF Smart Tether over serial (docs/protocols/nmea-kcf.md, "KCF Smart Tether", "$PKCFR"), in
// one of two modes:
//
//   absolute: KCF's software outputs the ROV's own position as NMEA GGA (quality 1 or 6,
//             recorded as sent); the offset is already resolved, no boat heading needed.
//   relative: $PKCFR offsets of the ROV from the tether's topside reference point, each with
//             its frame (T true north, M magnetic north, B boat body).
//
// The source is keyed by its port (the device "tether"), never by talker: KCF's GGA says "GP"
// like the boat GPS. Records of the other mode are still published (nothing is hidden from the
// log or the pose estimator) but counted as "other_mode_records" and reported once, since they
// usually mean the mode is set wrong. A listener: may_send is the default, nothing.

#include <chrono>

#include "cavemap/drivers/device_config.hpp"
#include "cavemap/drivers/gps/hunting_nmea_listener.hpp"

namespace cavemap::drivers::tether {

enum class TetherMode { absolute, relative };

struct KcfTetherOptions {
  TetherMode mode = TetherMode::absolute;
  gps::BaudHunter::Options hunt;
  std::chrono::milliseconds silence{2000};  // ten missed fixes at 5 Hz
};

class KcfTetherDriver final : public gps::HuntingNmeaListener {
 public:
  explicit KcfTetherDriver(const KcfTetherOptions& options)
      : HuntingNmeaListener(options.hunt, options.silence), mode_(options.mode) {}

  [[nodiscard]] std::string_view name() const override { return "kcf-tether"; }
  void on_open(DriverContext& ctx) override;
  void on_record(protocol::Record& record, DriverContext& ctx) override;

 private:
  [[nodiscard]] bool expected(const protocol::Record& record) const;

  TetherMode mode_;
  bool streaming_ = false;
  bool warned_other_mode_ = false;
};

// Keys: mode ("absolute" | "relative"), hunt_baud, hunt_window_ms, silence_ms.
DriverFactory configure_kcf_tether(protocol::ConfigNode& node);
// Its keys and their defaults (docs/config.md, driver `kcf-tether`).
[[nodiscard]] protocol::KeyDefaults kcf_tether_driver_keys();

}  // namespace cavemap::drivers::tether
