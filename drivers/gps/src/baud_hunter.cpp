#include "cavemap/drivers/gps/baud_hunter.hpp"

#include <algorithm>

#include <fmt/format.h>

namespace cavemap::drivers::gps {
namespace {

// Passes frames through and counts them.
class CountingFramer final : public protocol::Framer, private protocol::FrameSink {
 public:
  CountingFramer(std::unique_ptr<protocol::Framer> inner, std::shared_ptr<std::uint64_t> count)
      : inner_(std::move(inner)), count_(std::move(count)) {}
  void feed(protocol::Bytes chunk, protocol::RxTime time, protocol::FrameSink& sink) override {
    sink_ = &sink;
    inner_->feed(chunk, time, *this);
    sink_ = nullptr;
  }
  void finish() override { inner_->finish(); }
  void reset() override { inner_->reset(); }
  [[nodiscard]] const protocol::FramerStats& stats() const override { return inner_->stats(); }

 private:
  void on_frame(const protocol::Frame& frame) override {
    ++*count_;
    sink_->on_frame(frame);
  }
  std::unique_ptr<protocol::Framer> inner_;
  std::shared_ptr<std::uint64_t> count_;
  protocol::FrameSink* sink_ = nullptr;
};

}  // namespace

BaudHunter::BaudHunter(Options options) : options_(options), current_(options.initial) {}

std::unique_ptr<protocol::Framer> BaudHunter::watch(std::unique_ptr<protocol::Framer> framer) {
  return std::make_unique<CountingFramer>(std::move(framer), frames_);
}

void BaudHunter::listen_at(unsigned baud, DriverContext& ctx) {
  if (const std::error_code ec = ctx.set_baud(baud)) {
    // A TCP bridge or a link that takes no rate: nothing to hunt.
    ctx.log().info("cannot set {} baud ({}); not hunting", baud, ec.message());
    hunting_ = false;
    return;
  }
  current_ = baud;
  frames_at_switch_ = *frames_;
  hunting_ = true;
  ctx.set_state(protocol::DeviceState::handshaking,
                fmt::format("hunting the baud rate: listening at {}", baud));
  ctx.start_timer(kTimerId, options_.window);
}

void BaudHunter::on_open(DriverContext& ctx) {
  if (!options_.enabled) return;
  listen_at(last_good_ != 0 ? last_good_ : options_.initial, ctx);
}

void BaudHunter::lock(DriverContext& ctx) {
  hunting_ = false;
  ctx.cancel_timer(kTimerId);
  if (current_ != last_good_) ctx.log().info("NMEA sentences at {} baud", current_);
  last_good_ = current_;
}

bool BaudHunter::on_record(DriverContext& ctx) {
  if (!hunting_ || frames_here() < 2) return false;
  lock(ctx);
  return true;
}

bool BaudHunter::on_timer(int id, DriverContext& ctx) {
  if (id != kTimerId) return false;
  if (!hunting_) return true;
  if (frames_here() >= 1) {
    lock(ctx);
    return true;
  }
  // The next rate in the table after the current one (the configured rate may be off-table).
  const auto* next = std::upper_bound(kRates.begin(), kRates.end(), current_);
  const unsigned rate = next == kRates.end() ? kRates.front() : *next;
  ctx.count("baud_changes");
  ctx.log().debug("no NMEA at {} baud; trying {}", current_, rate);
  listen_at(rate, ctx);
  return true;
}

void BaudHunter::on_silent(DriverContext& ctx) {
  // The receiver may have been switched to another rate (or replaced): hunt again, starting
  // with the rate that worked.
  if (!options_.enabled || hunting_) return;
  listen_at(current_, ctx);
}

}  // namespace cavemap::drivers::gps
