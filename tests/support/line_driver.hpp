#pragma once
// A minimal line-oriented wire format and driver for testing the device machinery itself:
// frames are LF-terminated lines of printable ASCII (at most 64 bytes), "PING" lines make the
// driver answer "PONG\n", and anything else decodes to a SonarAux record carrying the text.

#include <memory>

#include "cavemap/drivers/device_driver.hpp"

namespace cavemap::test {

std::unique_ptr<protocol::Framer> make_line_framer();
std::unique_ptr<protocol::FrameDecoder> make_line_decoder();

class LineDriver final : public drivers::DeviceDriver {
 public:
  explicit LineDriver(std::chrono::milliseconds silence = std::chrono::seconds(2))
      : silence_(silence) {}
  [[nodiscard]] std::string_view name() const override { return "line"; }
  [[nodiscard]] std::unique_ptr<protocol::Framer> make_framer() override {
    return make_line_framer();
  }
  [[nodiscard]] std::unique_ptr<protocol::FrameDecoder> make_decoder() override {
    return make_line_decoder();
  }
  void on_open(drivers::DriverContext& ctx) override {
    ++opens;
    ctx_ = &ctx;
  }
  void on_record(protocol::Record& record, drivers::DriverContext& ctx) override;
  void on_close() override { ctx_ = nullptr; }
  void on_silent(drivers::DriverContext&) override { ++silences; }
  [[nodiscard]] bool may_send(protocol::Bytes bytes) const override;
  [[nodiscard]] std::chrono::milliseconds silence_timeout() const override { return silence_; }

  // Lets a test send through the session while connected (nullptr otherwise).
  drivers::DriverContext* context() { return ctx_; }

  int opens = 0;
  int silences = 0;

 private:
  std::chrono::milliseconds silence_;
  drivers::DriverContext* ctx_ = nullptr;
};

}  // namespace cavemap::test
