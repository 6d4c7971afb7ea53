#pragma once
// The NMEA output's cable side: a serial port to a chart plotter, or a pseudo-terminal the
// daemon creates for a local program that wants a serial port (its slave symlinked at
// `nmea.pty_link`).
//
// Write-only. A serial port that fails (a USB adapter pulled) is closed and reopened at the
// next write two seconds later or more; before every open its path is checked against the
// configured devices again, through symlinks and USB discovery, so that a renamed or
// re-enumerated line of the ROV, the tether or the GPS is never written to. A pty with nobody
// reading is flushed instead of written, so a reader that opens it later starts with the
// current position, not minutes of stale ones.

#include <chrono>
#include <cstdint>
#include <memory>
#include <string>

#include <spdlog/logger.h>
#include <boost/asio/io_context.hpp>
#include <nlohmann/json.hpp>

#include "cavemap/daemon/nmea_output_config.hpp"
#include "cavemap/drivers/serial_transport.hpp"

namespace cavemap::daemon {

class NmeaLineOutput {
 public:
  enum class Kind { serial, pty };
  NmeaLineOutput(boost::asio::io_context& io, const NmeaOutputConfig& config, Kind kind);
  ~NmeaLineOutput();
  NmeaLineOutput(const NmeaLineOutput&) = delete;
  NmeaLineOutput& operator=(const NmeaLineOutput&) = delete;

  void start();
  void stop();
  void write(const std::string& text);
  [[nodiscard]] nlohmann::json status() const;

 private:
  void open_serial();
  void open_pty();
  void close_pty();
  // The configured device this path is, resolved now; empty if none.
  [[nodiscard]] std::string device_at(const std::string& path) const;

  boost::asio::io_context& io_;
  const NmeaOutputConfig& config_;
  Kind kind_;
  std::shared_ptr<spdlog::logger> log_;
  std::shared_ptr<drivers::SerialTransport> serial_;
  int pty_master_ = -1;
  std::string pty_slave_;
  std::chrono::steady_clock::time_point next_open_{};
  std::string state_ = "closed";
  std::string message_;
  std::uint64_t bytes_out_ = 0;
  std::uint64_t writes_dropped_ = 0;    // queue full (serial) or tty buffer full (pty)
  std::uint64_t writes_no_reader_ = 0;  // pty: nobody had it open
  std::uint64_t opens_ = 0;
  std::uint64_t refused_ = 0;  // the path was a device's
  bool running_ = false;
};

}  // namespace cavemap::daemon
