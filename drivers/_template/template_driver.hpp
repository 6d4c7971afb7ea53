#pragma once
// TEMPLATE: the skeleton of a device driver. It compiles (so it cannot rot) but is not
// registered. To add a device family:
//
//   1. protocol/include/cavemap/protocol/<family>/ and protocol/src/<family>/: a Framer and a
//      FrameDecoder (pure, no I/O), their records in protocol/.../records/, and their JSON in
//      protocol/src/record_json.cpp; register the wire format in protocol/src/wire_formats.cpp
//      so `cavemap decode --driver <name>` works.
//   2. drivers/<family>/: copy these two files; fill in the hooks you need; list them in
//      drivers/CMakeLists.txt; add a DriverEntry in drivers/src/driver_registry.cpp.
//   3. tools/sim/: a simulated device on a pseudo-terminal that uses the protocol's encoders.
//   4. tests/: unit tests of the framer and decoder on the reference's bytes (every error path),
//      golden captures under tests/golden/data/<family>/, a pty test of the driver against the
//      simulator, and a fuzz target in tests/fuzz/.
//   5. systemd/cavemapd.sample.json and docs/config.md: every new key with its default.

#include "cavemap/drivers/device_config.hpp"
#include "cavemap/drivers/device_driver.hpp"

namespace cavemap::drivers::template_driver {

struct Options {
  // Every setting the driver reads from devices.<name>, with its default (written here only).
  std::chrono::milliseconds silence{3000};
};

class TemplateDriver final : public DeviceDriver {
 public:
  explicit TemplateDriver(Options options) : options_(options) {}

  [[nodiscard]] std::string_view name() const override { return "template"; }
  [[nodiscard]] std::unique_ptr<protocol::Framer> make_framer() override;
  [[nodiscard]] std::unique_ptr<protocol::FrameDecoder> make_decoder() override;
  void on_open(DriverContext& ctx) override;
  void on_record(protocol::Record& record, DriverContext& ctx) override;
  void on_timer(int id, DriverContext& ctx) override;
  void on_silent(DriverContext& ctx) override;
  [[nodiscard]] std::chrono::milliseconds silence_timeout() const override {
    return options_.silence;
  }
  // Listeners keep the default may_send() (nothing may be sent).

 private:
  Options options_;
};

// Parses the driver's keys; the registry entry points here.
DriverFactory configure(protocol::ConfigNode& node);
// Its keys and their defaults, for the registry entry too (docs/config.md must list them).
[[nodiscard]] protocol::KeyDefaults keys();

}  // namespace cavemap::drivers::template_driver
