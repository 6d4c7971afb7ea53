// videoray-pro4: read-only polling of the Pro 4 over PRO4 (docs/protocols/videoray.md, "Pro 4"), or
// a passive listener when another master (Cockpit) owns the half-duplex bus
// (docs/protocols/videoray.md, "Pro 4 bus sharing").
//
// Polling is strictly one request at a time, as a half-duplex RS-485 link needs: a read of
// depth, heading, pitch and roll (8 bytes from 0x66) every poll interval; after it, when due, a
// read of the water temperature (2 bytes from 0x7A). A request unanswered within the reply
// timeout is sent again up to `retries` times, then given up (counted) and polling goes on:
// a vehicle that comes back is picked up by the next poll.

#include <algorithm>

#include <fmt/format.h>

#include "cavemap/drivers/rov/videoray.hpp"
#include "cavemap/protocol/videoray/pro4.hpp"
#include "cavemap/protocol/videoray/pro4_decoder.hpp"
#include "true_heading.hpp"

namespace cavemap::drivers::rov {
namespace {

namespace pro4 = protocol::videoray::pro4;
using std::chrono::milliseconds;

constexpr std::uint8_t kAttitudeRegisters = 8;     // pressure, heading, pitch, roll (0x66-0x6D)
constexpr std::uint8_t kTemperatureRegisters = 2;  // water temperature (0x7A-0x7B)

struct Pro4DriverOptions {
  protocol::videoray::Pro4Options decoder;
  bool poll = true;  // false: "listen" mode, never transmits
  milliseconds poll_interval{100};
  milliseconds temperature_interval{5000};  // 0: never
  milliseconds reply_timeout{100};
  int retries = 2;
  milliseconds silence{2000};
};

class VideoRayPro4Driver final : public DeviceDriver {
 public:
  VideoRayPro4Driver(Pro4DriverOptions options, pro4::ReadRequest attitude,
                     pro4::ReadRequest temperature)
      : options_(options), attitude_(std::move(attitude)), temperature_(std::move(temperature)) {}

  [[nodiscard]] std::string_view name() const override { return "videoray-pro4"; }
  [[nodiscard]] std::unique_ptr<protocol::Framer> make_framer() override {
    return pro4::make_framer();
  }
  [[nodiscard]] std::unique_ptr<protocol::FrameDecoder> make_decoder() override {
    return std::make_unique<pro4::Decoder>(options_.decoder, [this](std::string_view counter) {
      if (ctx_ != nullptr) ctx_->count(counter);
    });
  }

  void on_open(DriverContext& ctx) override {
    ctx_ = &ctx;
    announced_ = false;
    pending_ = Pending::none;
    temperature_due_ns_ = 0;  // the first cycle reads the temperature too
    if (options_.poll) send_attitude(ctx);
  }

  void on_record(protocol::Record& record, DriverContext& ctx) override {
    auto* t = std::get_if<protocol::RovTelemetry>(&record);
    if (t == nullptr) return;
    complete_true_heading(*t, ctx.environment());
    if (!announced_) {
      ctx.set_state(protocol::DeviceState::streaming,
                    options_.poll ? fmt::format("polling every {} ms (read-only)",
                                                options_.poll_interval.count())
                                  : std::string("listening (passive, never sends)"));
      announced_ = true;
    }
    if (!options_.poll) return;
    const bool answers_attitude =
        pending_ == Pending::attitude && (t->depth_m || t->heading_mag_deg);
    const bool answers_temperature = pending_ == Pending::temperature && t->water_temp_c;
    if (answers_attitude || answers_temperature) {
      ctx.cancel_timer(kReplyTimer);
      next_after(pending_, ctx);
    }
  }

  void on_timer(int id, DriverContext& ctx) override {
    if (id == kPollTimer) {
      send_attitude(ctx);
    } else if (id == kReplyTimer && pending_ != Pending::none) {
      if (attempts_ <= options_.retries) {
        ctx.count("retries");
        send_pending(ctx);
      } else {
        ctx.count(pending_ == Pending::attitude ? "attitude_timeouts" : "temperature_timeouts");
        next_after(pending_, ctx);
      }
    }
  }

  void on_close() override {
    ctx_ = nullptr;
    pending_ = Pending::none;
  }

  // Safety: exactly the CSR read frames of this node (LENGTH 0, FLAGS 0x80 | n, no forbidden
  // register); in listen mode, nothing.
  [[nodiscard]] bool may_send(protocol::Bytes bytes) const override {
    return options_.poll && pro4::is_csr_read(bytes, options_.decoder.node);
  }
  [[nodiscard]] milliseconds silence_timeout() const override { return options_.silence; }

 private:
  enum class Pending : std::uint8_t { none, attitude, temperature };
  static constexpr int kPollTimer = 1;
  static constexpr int kReplyTimer = 2;

  void send_attitude(DriverContext& ctx) {
    attitude_sent_ns_ = ctx.now().steady_ns;
    start(Pending::attitude, ctx);
  }

  void start(Pending what, DriverContext& ctx) {
    pending_ = what;
    attempts_ = 0;
    send_pending(ctx);
  }

  void send_pending(DriverContext& ctx) {
    const pro4::ReadRequest& r = pending_ == Pending::attitude ? attitude_ : temperature_;
    ++attempts_;
    ctx.count(pending_ == Pending::attitude ? "attitude_polls" : "temperature_polls");
    if (!ctx.send(r.bytes())) ctx.count("send_failures");
    ctx.start_timer(kReplyTimer, options_.reply_timeout);
  }

  // What follows `done` (answered or given up): the temperature when due, else the next
  // attitude poll one interval after the last one started.
  void next_after(Pending done, DriverContext& ctx) {
    pending_ = Pending::none;
    const std::int64_t now = ctx.now().steady_ns;
    if (done == Pending::attitude && options_.temperature_interval.count() > 0 &&
        now >= temperature_due_ns_) {
      temperature_due_ns_ =
          now + std::chrono::duration_cast<std::chrono::nanoseconds>(options_.temperature_interval)
                    .count();
      start(Pending::temperature, ctx);
      return;
    }
    const std::int64_t interval_ns =
        std::chrono::duration_cast<std::chrono::nanoseconds>(options_.poll_interval).count();
    const std::int64_t wait_ns = std::max<std::int64_t>(0, attitude_sent_ns_ + interval_ns - now);
    ctx.start_timer(kPollTimer,
                    std::chrono::duration_cast<milliseconds>(std::chrono::nanoseconds(wait_ns)));
  }

  Pro4DriverOptions options_;
  pro4::ReadRequest attitude_;
  pro4::ReadRequest temperature_;
  DriverContext* ctx_ = nullptr;  // the session; set while connected
  bool announced_ = false;
  Pending pending_ = Pending::none;
  int attempts_ = 0;
  std::int64_t attitude_sent_ns_ = 0;
  std::int64_t temperature_due_ns_ = 0;
};

pro4::ReadRequest read_request(protocol::ConfigNode& node, std::uint8_t rov, std::uint8_t addr,
                               std::uint8_t n) {
  auto r = pro4::csr_read(rov, addr, n);
  if (!r) node.fail("node", r.error());
  return std::move(*r);
}

const protocol::ConfigKeys<Pro4DriverOptions>& pro4_driver_keys() {
  using O = Pro4DriverOptions;
  static const protocol::ConfigKeys<O> keys = protocol::joined<O>({
      protocol::within(&O::decoder, protocol::videoray::pro4_keys()),
      {
          protocol::custom<O>(
              "mode",
              [](protocol::ConfigNode& n, O& o) {
                o.poll =
                    n.get_choice("mode", o.poll ? "poll" : "listen", {"poll", "listen"}) == "poll";
              },
              [](const O& o) { return nlohmann::json(o.poll ? "poll" : "listen"); }),
          protocol::key("poll_interval_ms", &O::poll_interval, 10, 60'000),
          protocol::key("temperature_interval_ms", &O::temperature_interval, 0, 3'600'000),
          protocol::key("reply_timeout_ms", &O::reply_timeout, 5, 10'000),
          protocol::key("retries", &O::retries, 0, 10),
          protocol::key("silence_ms", &O::silence, 100, 3'600'000),
      },
  });
  return keys;
}

}  // namespace

DriverFactory configure_videoray_pro4(protocol::ConfigNode& node) {
  Pro4DriverOptions o;
  read_keys(node, pro4_driver_keys(), o);
  if (o.temperature_interval.count() != 0 && o.temperature_interval < o.poll_interval) {
    node.fail("temperature_interval_ms",
              fmt::format("{} is shorter than poll_interval_ms ({}); use 0 to never read it",
                          o.temperature_interval.count(), o.poll_interval.count()));
  }
  const std::uint8_t rov = o.decoder.node;
  pro4::ReadRequest attitude = read_request(node, rov, pro4::reg::kPressure, kAttitudeRegisters);
  pro4::ReadRequest temperature =
      read_request(node, rov, pro4::reg::kWaterTemp, kTemperatureRegisters);
  return [o, attitude, temperature] {
    return std::make_unique<VideoRayPro4Driver>(o, attitude, temperature);
  };
}

protocol::KeyDefaults videoray_pro4_keys() {
  protocol::KeyDefaults out;
  add_defaults(out, "", pro4_driver_keys());
  return out;
}

}  // namespace cavemap::drivers::rov
