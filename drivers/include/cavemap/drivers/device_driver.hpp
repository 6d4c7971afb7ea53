#pragma once
// What makes one device family different from another (gpsd's driver method table, in C++).
//
// The DeviceSession owns everything every device needs: the transport, reopening, time stamps,
// the raw-byte tee to the log, framing, counters, silence detection and publishing. A driver
// supplies only its wire format and its behaviour: the handshake, polling, recovery. Copy
// drivers/_template/ to start a new one; its header lists every file to touch.

#include <chrono>
#include <memory>
#include <string_view>

#include <spdlog/logger.h>

#include "cavemap/drivers/environment.hpp"
#include "cavemap/protocol/common/decoder.hpp"
#include "cavemap/protocol/common/framer.hpp"
#include "cavemap/protocol/records.hpp"

namespace cavemap::drivers {

// The session's services, for the driver. All calls happen on the event-loop thread.
class DriverContext {
 public:
  // Queues bytes for the device. The session refuses (and counts) anything the driver's
  // may_send() rejects, so a driver bug cannot put a forbidden command on the wire.
  virtual bool send(protocol::ByteVector bytes) = 0;
  // handshaking, streaming or error; the session derives absent/opening/silent itself.
  virtual void set_state(protocol::DeviceState state, std::string_view why) = 0;
  // One-shot timers by id; starting an id again re-arms it. Expiry calls on_timer(id).
  virtual void start_timer(int id, std::chrono::milliseconds after) = 0;
  virtual void cancel_timer(int id) = 0;
  virtual std::error_code set_baud(unsigned baud) = 0;
  // Publishes a record the driver made itself (the decoded ones are published by the session).
  virtual void publish(protocol::Record record) = 0;
  // A named driver counter shown in the device status ("re_requests", "mot_err", ...).
  virtual void count(std::string_view counter, std::uint64_t n = 1) = 0;
  [[nodiscard]] virtual protocol::RxTime now() const = 0;
  [[nodiscard]] virtual spdlog::logger& log() = 0;
  // Facts from other devices (e.g. the GPS's magnetic variation); may be empty.
  [[nodiscard]] virtual const Environment& environment() const = 0;

 protected:
  ~DriverContext() = default;
};

class DeviceDriver {
 public:
  virtual ~DeviceDriver() = default;

  [[nodiscard]] virtual std::string_view name() const = 0;  // registry name, e.g. "seanet"
  // A fresh framer and decoder for each connection.
  [[nodiscard]] virtual std::unique_ptr<protocol::Framer> make_framer() = 0;
  [[nodiscard]] virtual std::unique_ptr<protocol::FrameDecoder> make_decoder() = 0;

  // The port is open (a new connection): start the handshake or polling here.
  virtual void on_open(DriverContext&) {}
  // Every decoded record, before it is published; the driver may amend it (e.g. stamp the
  // mounting on a sonar ping, add true heading to telemetry).
  virtual void on_record(protocol::Record&, DriverContext&) {}
  virtual void on_timer(int /*id*/, DriverContext&) {}
  // No valid frame for silence_timeout(): e.g. send the handshake again.
  virtual void on_silent(DriverContext&) {}
  // The connection is gone (error or stop). Timers are already cancelled.
  virtual void on_close() {}

  // Safety: the only bytes this driver may ever write. Default: nothing (a listener).
  [[nodiscard]] virtual bool may_send(protocol::Bytes) const { return false; }
  [[nodiscard]] virtual std::chrono::milliseconds silence_timeout() const {
    return std::chrono::seconds(3);
  }
};

}  // namespace cavemap::drivers
