#pragma once
// The boat's GPS receiver over serial (USB or RS-232), NMEA 0183 (docs/protocols/nmea-kcf.md, "NMEA
// 0183 framing", "Sentences", "Receiver quirks", "USB GPS receivers").
//
// A listener: it never writes (and so never switches a receiver's protocol, which freezes some,
// gpscap.ini on the BU-353-S4). The baud rate is hunted unless told not to. Every decoded
// sentence is published; RMC's magnetic variation (east positive) rides on its GnssFix, which
// the daemon hands to the ROV compass (drivers::Environment).

#include <chrono>

#include "cavemap/drivers/device_config.hpp"
#include "cavemap/drivers/gps/baud_hunter.hpp"
#include "cavemap/drivers/gps/hunting_nmea_listener.hpp"
#include "cavemap/protocol/common/config_keys.hpp"

namespace cavemap::drivers::gps {

struct NmeaGpsOptions {
  BaudHunter::Options hunt;
  std::chrono::milliseconds silence{3000};  // three missed 1 Hz cycles
};

class NmeaGpsDriver final : public HuntingNmeaListener {
 public:
  explicit NmeaGpsDriver(const NmeaGpsOptions& options)
      : HuntingNmeaListener(options.hunt, options.silence) {}

  [[nodiscard]] std::string_view name() const override { return "nmea-gps"; }
  void on_open(DriverContext& ctx) override;
  void on_record(protocol::Record& record, DriverContext& ctx) override;

 private:
  bool had_fix_ = false;
  bool reported_ = false;  // streaming claimed on this connection
};

// Keys: hunt_baud, hunt_window_ms, silence_ms (docs/config.md).
DriverFactory configure_nmea_gps(protocol::ConfigNode& node);

// Its keys and their defaults (docs/config.md, driver `nmea-gps`).
[[nodiscard]] protocol::KeyDefaults nmea_gps_driver_keys();

// The keys the NMEA listeners share (also read by the Smart Tether driver): hunt_baud,
// hunt_window_ms.
[[nodiscard]] const protocol::ConfigKeys<BaudHunter::Options>& hunt_keys();
// The hunt's first rate: the device's "baud".
void read_hunt_start(protocol::ConfigNode& node, BaudHunter::Options& o);

}  // namespace cavemap::drivers::gps
