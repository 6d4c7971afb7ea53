#pragma once
// The device side of a serial line at a fixed baud rate, over a PtyEndpoint. A pty carries
// bytes whatever rate either side set, but a real UART does not: when the host listens at
// another rate, every byte arrives as framing garbage. UartLine paces the device's bytes at its
// own rate (10 bits a byte, 8N1) and, for each slice as it goes out, reads the rate the host
// set on the pty (ptys keep termios speeds): a mismatch turns the slice into noise. So a
// driver's baud hunting meets what a wrong rate really looks like, at the moment it listens.
//
// Like a receiver's transmit buffer it is bounded: output that does not fit is dropped (and
// counted), as a u-blox drops messages when its port is too slow for its sentence set.

#include <chrono>
#include <cstdint>
#include <deque>
#include <memory>
#include <optional>
#include <random>
#include <string_view>

#include <boost/asio/io_context.hpp>
#include <boost/asio/steady_timer.hpp>

#include "cavemap/sim/pty_endpoint.hpp"

namespace cavemap::sim {

class UartLine {
 public:
  // `endpoint` should not pace (baud 0): the line does. Its transmit buffer holds `buffer_s`
  // seconds of output at the device's rate.
  UartLine(boost::asio::io_context& io, PtyEndpoint& endpoint, unsigned device_baud,
           std::uint64_t seed, double buffer_s = 2.0);
  ~UartLine();
  UartLine(const UartLine&) = delete;
  UartLine& operator=(const UartLine&) = delete;

  // Queues bytes for transmission; false (and counted) if the transmit buffer is full.
  bool write(std::string_view bytes);

  // The rate the host last set on the pty; nullopt when not connected.
  [[nodiscard]] std::optional<unsigned> host_baud() const;
  [[nodiscard]] unsigned device_baud() const { return device_baud_; }
  [[nodiscard]] std::uint64_t garbled_bytes() const { return garbled_bytes_; }
  [[nodiscard]] std::uint64_t dropped_writes() const { return dropped_writes_; }
  [[nodiscard]] std::size_t queued() const { return queue_.size(); }

 private:
  void tick();

  PtyEndpoint& endpoint_;
  unsigned device_baud_;
  std::size_t capacity_;
  std::mt19937_64 rng_;
  std::deque<std::uint8_t> queue_;
  boost::asio::steady_timer timer_;
  bool ticking_ = false;
  std::chrono::steady_clock::time_point origin_{};
  std::uint64_t sent_since_origin_ = 0;
  std::uint64_t garbled_bytes_ = 0;
  std::uint64_t dropped_writes_ = 0;
  std::shared_ptr<bool> alive_ = std::make_shared<bool>(true);
};

}  // namespace cavemap::sim
