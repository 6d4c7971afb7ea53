#pragma once
// Baud-rate hunting for NMEA listeners (docs/protocols/nmea-kcf.md, "NMEA 0183 framing": 4800 is
// the standard, many receivers run at 9600, 38400 or 115200). Like gpsd: listen at one rate for a
// window; if no valid sentence arrives, try the next. Two checksum-valid sentences at a rate lock
// it (one at the end of a window also does: noise almost never passes an NMEA checksum). Silence or
// a reopen starts the hunt again, from the last rate that worked. A USB-CDC receiver (ttyACM)
// ignores the rate, so it locks at the first one tried.
//
// Used by the NMEA GPS and Smart Tether drivers: they wrap their framer with watch() and
// forward their hooks.

#include <array>
#include <chrono>
#include <cstdint>
#include <memory>

#include "cavemap/drivers/device_driver.hpp"

namespace cavemap::drivers::gps {

class BaudHunter {
 public:
  // NMEA 0183's own rate: a listener's default baud (the driver table's) and the hunt's start.
  static constexpr unsigned kStandardBaud = 4800;
  static constexpr std::array<unsigned, 4> kRates = {kStandardBaud, 9600, 38400, 115200};
  // Driver timer id of the hunt window (drivers using the hunter keep clear of it).
  static constexpr int kTimerId = 9001;

  struct Options {
    bool enabled = true;
    unsigned initial = kStandardBaud;        // the configured baud: tried first
    std::chrono::milliseconds window{2500};  // a 1 Hz receiver sends a burst at least once
  };

  explicit BaudHunter(Options options);

  // Counts the checksum-valid frames `framer` delivers.
  [[nodiscard]] std::unique_ptr<protocol::Framer> watch(std::unique_ptr<protocol::Framer> framer);

  void on_open(DriverContext& ctx);
  // After each decoded record; true when this locked the rate.
  bool on_record(DriverContext& ctx);
  // True if the timer was the hunter's.
  bool on_timer(int id, DriverContext& ctx);
  void on_silent(DriverContext& ctx);

  [[nodiscard]] bool hunting() const { return hunting_; }
  [[nodiscard]] unsigned baud() const { return current_; }

 private:
  void listen_at(unsigned baud, DriverContext& ctx);
  void lock(DriverContext& ctx);
  [[nodiscard]] std::uint64_t frames_here() const { return *frames_ - frames_at_switch_; }

  Options options_;
  std::shared_ptr<std::uint64_t> frames_ = std::make_shared<std::uint64_t>(0);
  std::uint64_t frames_at_switch_ = 0;
  unsigned current_;
  unsigned last_good_ = 0;
  bool hunting_ = false;
};

}  // namespace cavemap::drivers::gps
