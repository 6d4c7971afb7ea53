#include "cavemap/drivers/device_session.hpp"

#include <algorithm>
#include <cerrno>
#include <utility>

#include <fmt/format.h>
#include <boost/asio/error.hpp>
#include <nlohmann/json.hpp>

#include "cavemap/drivers/clock.hpp"
#include "cavemap/protocol/common/log.hpp"
#include "cavemap/protocol/common/log_throttle.hpp"

namespace cavemap::drivers {
namespace {

using protocol::DeviceState;

// Errors that mean "the device is not there" rather than "something is wrong with it".
bool means_absent(std::error_code ec) {
  if (ec == make_error_code(LinkErrc::end_of_file)) return true;
  if (ec.category() == std::generic_category() || ec.category() == std::system_category()) {
    switch (ec.value()) {
      case ENOENT:
      case ENODEV:
      case ENXIO:
      case EIO:
      case ECONNREFUSED:
      case ECONNRESET:
      case EHOSTUNREACH:
      case ENETUNREACH:
      case EPIPE:
        return true;
      default:
        return false;
    }
  }
  return false;
}

const Environment& no_environment() {
  static const Environment kEmpty;
  return kEmpty;
}

}  // namespace

nlohmann::json to_json(const DeviceStatus& s) {
  nlohmann::json j = {{"name", s.name},
                      {"driver", s.driver},
                      {"transport", s.transport},
                      {"state", std::string(protocol::to_string(s.state))},
                      {"message", s.message},
                      {"bytes_in", s.bytes_in},
                      {"bytes_out", s.bytes_out},
                      {"frames", s.frames},
                      {"records", s.records},
                      {"decode_errors", s.decode_errors},
                      {"bad_frames", s.bad_frames},
                      {"skipped_bytes", s.skipped_bytes},
                      {"overruns", s.overruns},
                      {"opens", s.opens},
                      {"reconnects", s.reconnects},
                      {"writes_dropped", s.writes_dropped},
                      {"writes_refused", s.writes_refused},
                      {"counters", s.driver_counters}};
  j["last_frame_age_s"] =
      s.last_frame_age_s ? nlohmann::json(*s.last_frame_age_s) : nlohmann::json(nullptr);
  return j;
}

DeviceSession::DeviceSession(boost::asio::io_context& io, std::string name,
                             std::string transport_description, TransportFactory make_transport,
                             std::unique_ptr<DeviceDriver> driver, RawSink& raw_sink, Bus& bus,
                             ReopenBackoff backoff, const Environment* environment)
    : io_(io),
      name_(std::move(name)),
      transport_description_(std::move(transport_description)),
      make_transport_(std::move(make_transport)),
      driver_(std::move(driver)),
      raw_sink_(raw_sink),
      bus_(bus),
      backoff_(backoff),
      environment_(environment != nullptr ? environment : &no_environment()),
      log_(log::get(name_)),
      reopen_timer_(io),
      silence_timer_(io),
      next_backoff_(backoff.initial) {
  totals_.name = name_;
  totals_.driver = std::string(driver_->name());
  totals_.transport = transport_description_;
}

DeviceSession::~DeviceSession() {
  *alive_ = false;
  stop();
}

void DeviceSession::start() {
  if (running_) return;
  running_ = true;
  try_open();
}

void DeviceSession::stop() {
  if (!running_) return;
  running_ = false;
  reopen_timer_.cancel();
  close_link();
  set_public_state(DeviceState::absent, "stopped");
}

void DeviceSession::kick() {
  if (!running_ || transport_) return;
  reopen_timer_.cancel();
  next_backoff_ = backoff_.initial;
  try_open();
}

void DeviceSession::try_open() {
  if (!running_ || transport_) return;
  auto made = make_transport_(io_);
  if (!made) {
    const std::error_code ec = made.error();
    const std::string msg = fmt::format("{}: {}", transport_description_, ec.message());
    // Log once per distinct failure, not on every retry: a device that never appears is normal
    // (a cable not yet plugged in), and must not fill the journal.
    if (msg != last_open_error_) {
      log_->warn("cannot open {}; retrying", msg);
      last_open_error_ = msg;
    }
    set_public_state(means_absent(ec) ? DeviceState::absent : DeviceState::error, msg);
    schedule_reopen();
    return;
  }
  transport_ = std::move(*made);
  decoder_ =
      std::make_unique<protocol::StreamDecoder>(driver_->make_framer(), driver_->make_decoder());
  driver_state_.reset();
  last_open_error_.clear();
  set_public_state(DeviceState::opening, "opening");
  std::weak_ptr<bool> alive = alive_;
  transport_->start(TransportCallbacks{[this, alive] {
                                         if (!alive.expired()) on_open();
                                       },
                                       [this, alive](protocol::Bytes b, protocol::RxTime t) {
                                         if (!alive.expired()) on_bytes(b, t);
                                       },
                                       [this, alive](std::error_code ec, const std::string& what) {
                                         if (!alive.expired()) on_link_error(ec, what);
                                       }});
}

void DeviceSession::schedule_reopen() {
  if (!running_) return;
  reopen_timer_.expires_after(next_backoff_);
  next_backoff_ = std::min(next_backoff_ * 2, backoff_.max);
  std::weak_ptr<bool> alive = alive_;
  reopen_timer_.async_wait([this, alive](boost::system::error_code ec) {
    if (ec || alive.expired()) return;
    try_open();
  });
}

void DeviceSession::on_open() {
  ++totals_.opens;
  if (totals_.opens > 1) ++totals_.reconnects;
  log_->info("opened {}", transport_->describe());
  totals_.transport = transport_->describe();
  arm_silence_timer();
  driver_->on_open(*this);
}

void DeviceSession::on_bytes(protocol::Bytes bytes, protocol::RxTime time) {
  // 1. The log first: whatever happens next, these bytes are recorded.
  raw_sink_.on_raw(name_, Direction::rx, time, bytes);
  totals_.bytes_in += bytes.size();
  // 2. Frame, decode, publish (on_frame / on_record / on_decode_error below).
  decoder_->feed(bytes, time, *this);
}

void DeviceSession::on_frame(const protocol::Frame& frame) {
  last_frame_steady_ns_ = frame.time.steady_ns;
  next_backoff_ = backoff_.initial;  // the device works: a later loss starts the backoff afresh
  arm_silence_timer();
  if (state_ == DeviceState::opening || state_ == DeviceState::silent) {
    const DeviceState back = driver_state_.value_or(DeviceState::streaming);
    set_public_state(back,
                     back == DeviceState::streaming ? "valid frames arriving" : state_message_);
  }
}

void DeviceSession::on_record(protocol::Record&& record) {
  driver_->on_record(record, *this);
  ++totals_.records;
  bus_.publish(name_, record);
}

void DeviceSession::on_decode_error(const protocol::Frame& frame,
                                    const protocol::DecodeError& error) {
  ++decode_errors_logged_;
  if (!log::kRepeatedWarning.logs(decode_errors_logged_)) return;
  if (!log::kRepeatedWarning.counts(decode_errors_logged_)) {
    log_->warn("decode error: {} (frame {})", error.message, protocol::hex_dump(frame.bytes, 24));
  } else {
    log_->warn("{} decode errors so far; latest: {}", decode_errors_logged_, error.message);
  }
}

void DeviceSession::on_link_error(std::error_code ec, const std::string& what) {
  const std::string msg =
      fmt::format("{} {} failed: {}", transport_description_, what, ec.message());
  log_->warn("{}; reopening", msg);
  close_link();
  set_public_state(means_absent(ec) ? DeviceState::absent : DeviceState::error, msg);
  schedule_reopen();
}

void DeviceSession::close_link() {
  silence_timer_.cancel();
  for (auto& [id, t] : driver_timers_) {
    ++t.generation;
    t.timer->cancel();
  }
  if (transport_) {
    const TransportStats ts = transport_->stats();
    totals_.bytes_out += ts.bytes_out;
    totals_.writes_dropped += ts.writes_dropped;
    transport_->close();
    transport_.reset();
    driver_->on_close();
  }
  if (decoder_) {
    decoder_->finish();
    const protocol::StreamStats s = decoder_->stats();
    totals_.frames += s.framer.frames;
    totals_.bad_frames += s.framer.bad_frames;
    totals_.skipped_bytes += s.framer.skipped_bytes;
    totals_.overruns += s.framer.overruns;
    totals_.decode_errors += s.decode_errors;
    decoder_.reset();
  }
}

void DeviceSession::arm_silence_timer() {
  silence_timer_.expires_after(driver_->silence_timeout());
  std::weak_ptr<bool> alive = alive_;
  silence_timer_.async_wait([this, alive](boost::system::error_code ec) {
    if (ec || alive.expired() || !transport_) return;
    const double s = std::chrono::duration<double>(driver_->silence_timeout()).count();
    set_public_state(DeviceState::silent, fmt::format("no valid frame for {:.1f} s", s));
    driver_->on_silent(*this);
  });
}

void DeviceSession::set_public_state(DeviceState state, std::string message) {
  if (state == state_ && message == state_message_) return;
  const bool changed = state != state_;
  state_ = state;
  state_message_ = std::move(message);
  if (!changed) return;
  log_->info("state {}: {}", protocol::to_string(state_), state_message_);
  bus_.publish(name_, protocol::DeviceEvent{now(), name_, state_, state_message_});
}

// DriverContext ------------------------------------------------------------------------------

bool DeviceSession::send(protocol::ByteVector bytes) {
  if (!transport_) return false;
  if (!driver_->may_send(bytes)) {
    ++totals_.writes_refused;
    log_->error("refused to send {} bytes the {} driver may not send: {}", bytes.size(),
                driver_->name(), protocol::hex_dump(bytes));
    return false;
  }
  // Logged as sent at the moment it is queued: the log shows what the daemon asked for.
  raw_sink_.on_raw(name_, Direction::tx, now(), bytes);
  return transport_->send(std::move(bytes));
}

void DeviceSession::set_state(DeviceState state, std::string_view why) {
  driver_state_ = state;
  // While silent, the silence is the news; the driver's claim shows again with the next frame.
  if (state_ == DeviceState::silent) return;
  set_public_state(state, std::string(why));
}

void DeviceSession::start_timer(int id, std::chrono::milliseconds after) {
  DriverTimer& t = driver_timers_[id];
  if (!t.timer) t.timer = std::make_unique<boost::asio::steady_timer>(io_);
  const std::uint64_t generation = ++t.generation;
  t.timer->expires_after(after);
  std::weak_ptr<bool> alive = alive_;
  t.timer->async_wait([this, alive, id, generation](boost::system::error_code ec) {
    if (ec || alive.expired()) return;
    // A timer re-armed or cancelled after this expiry was queued must not fire.
    if (driver_timers_[id].generation != generation || !transport_) return;
    driver_->on_timer(id, *this);
  });
}

void DeviceSession::cancel_timer(int id) {
  auto it = driver_timers_.find(id);
  if (it == driver_timers_.end()) return;
  ++it->second.generation;
  it->second.timer->cancel();
}

std::error_code DeviceSession::set_baud(unsigned baud) {
  if (!transport_) return std::make_error_code(std::errc::not_connected);
  return transport_->set_baud(baud);
}

void DeviceSession::publish(protocol::Record record) {
  ++totals_.records;
  bus_.publish(name_, record);
}

void DeviceSession::count(std::string_view counter, std::uint64_t n) {
  totals_.driver_counters[std::string(counter)] += n;
}

protocol::RxTime DeviceSession::now() const {
  return drivers::now();
}

DeviceStatus DeviceSession::status() const {
  DeviceStatus s = totals_;
  s.state = state_;
  s.message = state_message_;
  if (decoder_) {
    const protocol::StreamStats d = decoder_->stats();
    s.frames += d.framer.frames;
    s.bad_frames += d.framer.bad_frames;
    s.skipped_bytes += d.framer.skipped_bytes;
    s.overruns += d.framer.overruns;
    s.decode_errors += d.decode_errors;
  }
  if (transport_) {
    const TransportStats ts = transport_->stats();
    s.bytes_out += ts.bytes_out;
    s.writes_dropped += ts.writes_dropped;
  }
  if (last_frame_steady_ns_ != 0) {
    s.last_frame_age_s =
        static_cast<double>(drivers::now().steady_ns - last_frame_steady_ns_) * 1e-9;
  }
  return s;
}

}  // namespace cavemap::drivers
