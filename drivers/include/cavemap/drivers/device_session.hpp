#pragma once
// One device: transport + driver + the invariant work around them (NVI, as spdlog's sinks).
//
// For every chunk read: 1. time-stamp (in the read handler), 2. hand the raw bytes to the
// RawSink, 3. frame, decode, let the driver see each record, publish it on the bus. The
// session counts everything, detects silence, and when the device goes away (EOF, EIO, ENODEV,
// path vanished) reports it and reopens with capped exponential backoff, so the daemon never
// stops for a loose cable.

#include <chrono>
#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <optional>
#include <string>

#include <spdlog/logger.h>
#include <boost/asio/io_context.hpp>
#include <boost/asio/steady_timer.hpp>
#include <nlohmann/json_fwd.hpp>
#include <tl/expected.hpp>

#include "cavemap/drivers/bus.hpp"
#include "cavemap/drivers/device_driver.hpp"
#include "cavemap/drivers/raw_sink.hpp"
#include "cavemap/drivers/transport.hpp"
#include "cavemap/protocol/common/stream_decoder.hpp"

namespace cavemap::drivers {

struct DeviceStatus {
  std::string name;
  std::string driver;
  std::string transport;  // describe() of the configured link
  protocol::DeviceState state = protocol::DeviceState::absent;
  std::string message;  // why the state is what it is
  std::uint64_t bytes_in = 0;
  std::uint64_t bytes_out = 0;
  std::uint64_t frames = 0;
  std::uint64_t records = 0;
  std::uint64_t decode_errors = 0;
  std::uint64_t bad_frames = 0;
  std::uint64_t skipped_bytes = 0;
  std::uint64_t overruns = 0;
  std::uint64_t opens = 0;       // successful opens
  std::uint64_t reconnects = 0;  // opens after the first
  std::uint64_t writes_dropped = 0;
  std::uint64_t writes_refused = 0;  // blocked by the driver's may_send() (a bug if ever > 0)
  std::optional<double> last_frame_age_s;
  std::map<std::string, std::uint64_t> driver_counters;
};

[[nodiscard]] nlohmann::json to_json(const DeviceStatus& status);

// Makes a transport for one open attempt (the path may come from discovery each time).
using TransportFactory = std::function<tl::expected<std::shared_ptr<Transport>, std::error_code>(
    boost::asio::io_context&)>;

struct ReopenBackoff {
  std::chrono::milliseconds initial{100};
  std::chrono::milliseconds max{1000};  // a returning device is reopened within about this
};

class DeviceSession final : private protocol::StreamSink, private DriverContext {
 public:
  DeviceSession(boost::asio::io_context& io, std::string name, std::string transport_description,
                TransportFactory make_transport, std::unique_ptr<DeviceDriver> driver,
                RawSink& raw_sink, Bus& bus, ReopenBackoff backoff = {},
                const Environment* environment = nullptr);
  ~DeviceSession();
  DeviceSession(const DeviceSession&) = delete;
  DeviceSession& operator=(const DeviceSession&) = delete;

  void start();
  void stop();
  // Try to open now instead of waiting for the backoff (e.g. on a USB hotplug event).
  void kick();

  [[nodiscard]] DeviceStatus status() const;
  [[nodiscard]] const std::string& name() const { return name_; }
  [[nodiscard]] protocol::DeviceState state() const { return state_; }

 private:
  // Connection lifecycle.
  void try_open();
  void schedule_reopen();
  void on_open();
  void on_bytes(protocol::Bytes bytes, protocol::RxTime time);
  void on_link_error(std::error_code ec, const std::string& what);
  void close_link();
  void arm_silence_timer();
  void set_public_state(protocol::DeviceState state, std::string message);

  // protocol::StreamSink
  void on_frame(const protocol::Frame& frame) override;
  void on_record(protocol::Record&& record) override;
  void on_decode_error(const protocol::Frame& frame, const protocol::DecodeError& error) override;

  // DriverContext
  bool send(protocol::ByteVector bytes) override;
  void set_state(protocol::DeviceState state, std::string_view why) override;
  void start_timer(int id, std::chrono::milliseconds after) override;
  void cancel_timer(int id) override;
  std::error_code set_baud(unsigned baud) override;
  void publish(protocol::Record record) override;
  void count(std::string_view counter, std::uint64_t n) override;
  [[nodiscard]] protocol::RxTime now() const override;
  [[nodiscard]] spdlog::logger& log() override { return *log_; }
  [[nodiscard]] const Environment& environment() const override { return *environment_; }

  struct DriverTimer {
    std::unique_ptr<boost::asio::steady_timer> timer;
    std::uint64_t generation = 0;
  };

  boost::asio::io_context& io_;
  std::string name_;
  std::string transport_description_;
  TransportFactory make_transport_;
  std::unique_ptr<DeviceDriver> driver_;
  RawSink& raw_sink_;
  Bus& bus_;
  ReopenBackoff backoff_;
  const Environment* environment_;
  std::shared_ptr<spdlog::logger> log_;
  std::shared_ptr<bool> alive_ = std::make_shared<bool>(true);  // guards queued handlers

  std::shared_ptr<Transport> transport_;
  std::unique_ptr<protocol::StreamDecoder> decoder_;
  boost::asio::steady_timer reopen_timer_;
  boost::asio::steady_timer silence_timer_;
  std::map<int, DriverTimer> driver_timers_;
  std::chrono::milliseconds next_backoff_;
  bool running_ = false;

  protocol::DeviceState state_ = protocol::DeviceState::absent;
  std::string state_message_ = "not started";
  // What the driver last claimed (handshaking/streaming/error); shown unless silent.
  std::optional<protocol::DeviceState> driver_state_;
  std::string last_open_error_;

  // Counters that outlive connections (the decoder's are folded in on close).
  DeviceStatus totals_;
  std::int64_t last_frame_steady_ns_ = 0;
  // Decode errors are logged first, then summarised, so a noisy line cannot flood the log.
  std::uint64_t decode_errors_logged_ = 0;
};

}  // namespace cavemap::drivers
