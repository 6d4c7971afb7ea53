#pragma once
// gpsd as the GPS source (docs/protocols/nmea-kcf.md, "gpsd JSON"): on many boat laptops gpsd
// already owns the receiver. Connects to gpsd's JSON socket (link "tcp", normally 127.0.0.1:2947),
// asks for JSON reports with ?WATCH, and takes TPV (and ATT's heading). When gpsd restarts the
// connection drops; the session reconnects with its backoff and on_open sends ?WATCH again.
//
// may_send admits exactly one byte string: the ?WATCH request.

#include <chrono>
#include <string>

#include "cavemap/drivers/device_config.hpp"

namespace cavemap::drivers::gps {

struct GpsdOptions {
  std::string device;                       // gpsd_device: only this gpsd device; "" = any
  std::chrono::milliseconds silence{5000};  // gpsd reports once per receiver cycle
};

class GpsdDriver final : public DeviceDriver {
 public:
  explicit GpsdDriver(GpsdOptions options) : options_(std::move(options)) {}

  [[nodiscard]] std::string_view name() const override { return "gpsd"; }
  [[nodiscard]] std::unique_ptr<protocol::Framer> make_framer() override;
  [[nodiscard]] std::unique_ptr<protocol::FrameDecoder> make_decoder() override;
  void on_open(DriverContext& ctx) override;
  void on_record(protocol::Record& record, DriverContext& ctx) override;
  [[nodiscard]] bool may_send(protocol::Bytes bytes) const override;
  [[nodiscard]] std::chrono::milliseconds silence_timeout() const override {
    return options_.silence;
  }

 private:
  GpsdOptions options_;
  bool had_fix_ = false;
  bool reported_ = false;
};

// Keys: gpsd_device, silence_ms; requires link "tcp".
DriverFactory configure_gpsd(protocol::ConfigNode& node);
// Its keys and their defaults (docs/config.md, driver `gpsd`).
[[nodiscard]] protocol::KeyDefaults gpsd_driver_keys();

}  // namespace cavemap::drivers::gps
