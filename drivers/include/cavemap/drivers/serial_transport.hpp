#pragma once
// boost::asio::serial_port over a real tty or a pseudo-terminal, in raw mode.

#include <cstddef>
#include <memory>
#include <string>

#include <boost/asio/io_context.hpp>
#include <boost/asio/serial_port.hpp>
#include <tl/expected.hpp>

#include "cavemap/drivers/stream_transport.hpp"

namespace cavemap::drivers {

struct SerialSettings {
  enum class Parity { none, odd, even };
  enum class StopBits { one, two };
  enum class FlowControl { none, software, hardware };

  std::string path;
  unsigned baud = 115200;
  unsigned data_bits = 8;
  Parity parity = Parity::none;
  StopBits stop_bits = StopBits::one;
  FlowControl flow_control = FlowControl::none;
  std::size_t max_queued_bytes = 64 * 1024;  // outgoing bytes held while the device is slow

  [[nodiscard]] std::string describe() const;  // "/dev/ttyUSB0@115200 8N1"
};

// termios rates Linux supports; anything else is a config error.
[[nodiscard]] bool is_supported_baud(unsigned baud);

class SerialTransport final : public StreamTransport<SerialTransport, boost::asio::serial_port> {
 public:
  // Opens and configures the port now (O_NOCTTY, raw, the settings above, stale input flushed).
  // A pty or tty that does not take a setting is an error; a non-tty (a FIFO) is accepted.
  static tl::expected<std::shared_ptr<SerialTransport>, std::error_code> open(
      boost::asio::io_context& io, const SerialSettings& settings);

  void start(TransportCallbacks callbacks) override;
  std::error_code set_baud(unsigned baud) override;
  [[nodiscard]] std::string describe() const override;

  SerialTransport(boost::asio::io_context& io, const SerialSettings& settings, int fd);

 private:
  void close_stream() override;

  SerialSettings settings_;
};

}  // namespace cavemap::drivers
