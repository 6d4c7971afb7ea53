#pragma once
// A byte pipe to one device: no framing, no knowledge of the protocol.
//
// Implementations own their outgoing buffers and keep exactly one write in flight (asio's
// chat_server pattern), with a bounded queue whose overflow is counted, never blocking the
// event loop. Everything runs on the one event-loop thread.

#include <cstdint>
#include <functional>
#include <string>
#include <system_error>

#include "cavemap/protocol/common/bytes.hpp"
#include "cavemap/protocol/common/rx_time.hpp"

namespace boost::system {
class error_code;
}

namespace cavemap::drivers {

// Link errors that are not errno values.
enum class LinkErrc { end_of_file = 1 };
[[nodiscard]] const std::error_category& link_category();
[[nodiscard]] inline std::error_code make_error_code(LinkErrc e) {
  return {static_cast<int>(e), link_category()};
}
// Asio's error codes as std::error_code: errno values in the generic category (so ENOENT,
// EIO, ECONNREFUSED compare as themselves), end of file as LinkErrc::end_of_file.
[[nodiscard]] std::error_code to_std_error(const boost::system::error_code& ec);

struct TransportStats {
  std::uint64_t bytes_out = 0;       // bytes the device has been given
  std::uint64_t writes_dropped = 0;  // send() calls refused because the queue was full
  std::uint64_t bytes_dropped = 0;
  std::size_t queued_bytes = 0;  // waiting to be written now
};

struct TransportCallbacks {
  std::function<void()> on_open;  // the link is up (serial: at once; TCP: connected)
  std::function<void(protocol::Bytes, protocol::RxTime)> on_bytes;
  // The link failed (EOF, EIO, ENODEV, connection refused, ...). The transport is closed
  // when this runs and is not used again; the owner opens a new one.
  std::function<void(std::error_code, const std::string& what)> on_error;
};

class Transport {
 public:
  virtual ~Transport() = default;
  // Starts the link and the read loop. Callbacks run on the event-loop thread until close().
  virtual void start(TransportCallbacks callbacks) = 0;
  // Queues bytes for the device; false (and counted) when the bounded queue is full.
  virtual bool send(protocol::ByteVector bytes) = 0;
  // Idempotent. After it returns, no callback runs again.
  virtual void close() = 0;
  virtual std::error_code set_baud(unsigned /*baud*/) {
    return std::make_error_code(std::errc::operation_not_supported);
  }
  [[nodiscard]] virtual std::string describe() const = 0;  // "serial:/dev/cavemap/sonar@115200 8N1"
  [[nodiscard]] virtual TransportStats stats() const = 0;
};

}  // namespace cavemap::drivers
