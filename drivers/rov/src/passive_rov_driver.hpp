#pragma once
// An ROV driver that only listens (the Pro III's control-box link, Cockpit's data export): it
// completes each telemetry record's true heading, says "streaming" at the first one on a
// connection, passes its decoder's counters to the session, and never sends a byte. A listener
// names itself and makes its framer and decoder; the rest is here once.

#include <chrono>
#include <string_view>

#include "cavemap/drivers/device_driver.hpp"
#include "cavemap/protocol/videoray/count_hook.hpp"
#include "true_heading.hpp"

namespace cavemap::drivers::rov {

class PassiveRovDriver : public DeviceDriver {
 public:
  // `streaming_why`: the state message at the first telemetry ("telemetry arriving ...").
  PassiveRovDriver(std::string_view streaming_why, std::chrono::milliseconds silence)
      : streaming_why_(streaming_why), silence_(silence) {}

  void on_open(DriverContext& ctx) override {
    ctx_ = &ctx;
    announced_ = false;
  }
  void on_record(protocol::Record& record, DriverContext& ctx) override {
    auto* t = std::get_if<protocol::RovTelemetry>(&record);
    if (t == nullptr) return;
    complete_true_heading(*t, ctx.environment());
    if (!announced_) {
      ctx.set_state(protocol::DeviceState::streaming, streaming_why_);
      announced_ = true;
    }
  }
  void on_close() override { ctx_ = nullptr; }
  // Safety: nothing, ever. (The default says so too; this says it where it is read.)
  [[nodiscard]] bool may_send(protocol::Bytes) const final { return false; }
  [[nodiscard]] std::chrono::milliseconds silence_timeout() const override { return silence_; }

 protected:
  // The decoder's counters, into the session's while connected (dropped between connections).
  [[nodiscard]] protocol::videoray::CountHook count_hook() {
    return [this](std::string_view counter) {
      if (ctx_ != nullptr) ctx_->count(counter);
    };
  }

 private:
  std::string_view streaming_why_;
  std::chrono::milliseconds silence_;
  DriverContext* ctx_ = nullptr;  // the session; set while connected
  bool announced_ = false;
};

}  // namespace cavemap::drivers::rov
