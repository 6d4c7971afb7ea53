#pragma once
// The device's end of a pseudo-terminal, for simulated devices and for tests.
//
// The host (cavemapd, or a test's SerialTransport) opens the slave through a stable symlink,
// exactly as it would open /dev/cavemap/sonar. Writes are paced at the configured baud rate
// (10 bits per byte, 8N1) so timing behaves like a real serial line; a device that nobody
// reads has a bounded backlog and drops the oldest bytes beyond it, as a UART would. The
// endpoint can hang up (cable pulled: the host's reads fail), and reappear at the same path.

#include <array>
#include <chrono>
#include <cstdint>
#include <deque>
#include <filesystem>
#include <functional>
#include <memory>
#include <string>
#include <system_error>

#include <boost/asio/io_context.hpp>
#include <boost/asio/posix/stream_descriptor.hpp>
#include <boost/asio/steady_timer.hpp>
#include <tl/expected.hpp>

#include "cavemap/protocol/common/bytes.hpp"
#include "cavemap/protocol/common/rx_time.hpp"

namespace cavemap::sim {

class PtyEndpoint {
 public:
  struct Options {
    std::filesystem::path link;  // symlink to the slave (replaced if present); empty: none
    unsigned baud = 115200;      // pacing of device->host bytes; 0 = as fast as possible
    std::size_t max_backlog = 1 << 20;
  };
  using OnReceive = std::function<void(protocol::Bytes bytes, protocol::RxTime time)>;

  static tl::expected<std::unique_ptr<PtyEndpoint>, std::error_code> create(
      boost::asio::io_context& io, Options options);
  ~PtyEndpoint();
  PtyEndpoint(const PtyEndpoint&) = delete;
  PtyEndpoint& operator=(const PtyEndpoint&) = delete;

  // The path the host opens: the symlink if one was asked for, else the slave's /dev/pts/N.
  [[nodiscard]] std::string path() const;
  [[nodiscard]] const std::string& slave_name() const { return slave_name_; }

  // Queues device->host bytes; they go out at the baud rate.
  void write(protocol::Bytes bytes);
  // Bytes the host wrote to the device.
  void on_receive(OnReceive handler) { on_receive_ = std::move(handler); }
  // A device that stops reading (flow-controlled, or hung): the host's writes back up.
  void set_reading(bool reading);

  // Cable pulled: the pty is closed (the host's reads fail with EIO) and the symlink removed.
  void hangup();
  // Cable back: a new pty, the symlink pointing at it again.
  std::error_code reappear();
  [[nodiscard]] bool connected() const { return master_ != nullptr; }

  void set_baud(unsigned baud) { options_.baud = baud; }
  [[nodiscard]] std::size_t backlog() const { return backlog_.size(); }
  [[nodiscard]] std::uint64_t bytes_written() const { return bytes_written_; }
  [[nodiscard]] std::uint64_t bytes_received() const { return bytes_received_; }
  [[nodiscard]] std::uint64_t bytes_dropped() const { return bytes_dropped_; }

  PtyEndpoint(boost::asio::io_context& io, Options options);

 private:
  std::error_code open_pty();
  void close_pty();
  void read_more();
  void pump();
  void schedule_pump(std::chrono::microseconds after);

  boost::asio::io_context& io_;
  Options options_;
  std::unique_ptr<boost::asio::posix::stream_descriptor> master_;
  int slave_fd_ = -1;  // held open so the master never sees "no slave" between host opens
  std::string slave_name_;
  boost::asio::steady_timer pump_timer_;
  bool pump_scheduled_ = false;
  bool waiting_writable_ = false;
  bool reading_ = true;
  bool read_pending_ = false;
  std::deque<std::uint8_t> backlog_;
  std::chrono::steady_clock::time_point pace_origin_{};
  std::uint64_t paced_bytes_ = 0;  // bytes sent since pace_origin_
  std::uint64_t bytes_written_ = 0;
  std::uint64_t bytes_received_ = 0;
  std::uint64_t bytes_dropped_ = 0;
  OnReceive on_receive_;
  std::array<std::uint8_t, 4096> read_buffer_{};
  std::shared_ptr<bool> alive_ = std::make_shared<bool>(true);
};

}  // namespace cavemap::sim
