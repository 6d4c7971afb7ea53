#pragma once
// A simulated USB/serial GPS receiver on a pseudo-terminal: 1 Hz epochs with the
// sentence set of a real receiver, drift, loss of fix and checksum errors, encoded with the
// production NMEA encoders (protocol/nmea/encoder.hpp).
//
//   u-blox 8 (NMEA 4.0, multi-GNSS, talker GN): RMC, VTG, GGA, GSA (GPS), GSA (GLONASS),
//            GPGSV..., GLGSV..., GLL; hhmmss.00, ddmm.mmmmm, DOPs to 2 decimals, 99.99 without
//            a fix.
//   SiRF IV (GlobalSat BU-353-S4, gpsd's test/daemon/bu353s4.log): GGA, GSA, GSV every fifth
//            epoch, RMC; talker GP; hhmmss.000, ddmm.mmmm, DOPs to 1 decimal.

#include <chrono>
#include <cstdint>
#include <filesystem>
#include <memory>
#include <optional>
#include <random>
#include <string>
#include <vector>

#include <boost/asio/io_context.hpp>
#include <boost/asio/steady_timer.hpp>
#include <tl/expected.hpp>

#include "cavemap/protocol/records/gnss.hpp"
#include "cavemap/sim/pty_endpoint.hpp"
#include "cavemap/sim/trajectory.hpp"
#include "cavemap/sim/uart_line.hpp"

namespace cavemap::sim {

enum class GpsModel { ublox, sirf };

struct GpsReceiverOptions {
  GpsModel model = GpsModel::ublox;
  std::filesystem::path link;  // where the pty appears (the host opens this)
  unsigned baud = 9600;        // the receiver's own rate (u-blox default 9600, SiRF 4800)
  std::chrono::milliseconds period{1000};
  double drift_sigma_m = 1.5;        // 1-sigma horizontal error, a consumer receiver's
  double drift_tau_s = 60.0;         // correlation time of that error (a slow wander, not jitter)
  double checksum_error_rate = 0.0;  // fraction of sentences with one corrupted character
  std::optional<double> magvar_deg;  // RMC's variation field (east positive); empty if unset
  std::uint64_t seed = 1;
  protocol::UtcDate start_date{2024, 3, 11};
  std::int64_t start_tod_ms = 14 * 3600 * 1000;  // 14:00:00 UTC
};

// The sentences of one epoch, as bytes: pure, so tests and golden files can use it directly.
class GpsSentenceGenerator {
 public:
  GpsSentenceGenerator(GpsReceiverOptions options, BoatTrajectory trajectory);
  // The epoch at `t_s` seconds after the start. Drift evolves from call to call.
  [[nodiscard]] std::vector<std::string> epoch(double t_s);
  void set_fix(bool has_fix) { has_fix_ = has_fix; }
  [[nodiscard]] bool has_fix() const { return has_fix_; }
  [[nodiscard]] std::uint64_t corrupted() const { return corrupted_; }
  // The position reported at the last epoch (truth + drift).
  [[nodiscard]] const protocol::GnssFix& last_fix() const { return last_fix_; }

 private:
  [[nodiscard]] std::vector<protocol::GnssSatellite> satellites(double t_s, int first_prn);
  void corrupt(std::string& sentence);

  GpsReceiverOptions options_;
  BoatTrajectory trajectory_;
  std::mt19937_64 rng_;
  bool has_fix_ = true;
  double drift_n_ = 0.0;
  double drift_e_ = 0.0;
  double last_t_ = 0.0;
  std::uint64_t epochs_ = 0;
  std::uint64_t corrupted_ = 0;
  protocol::GnssFix last_fix_;
};

class SimGpsReceiver {
 public:
  static tl::expected<std::unique_ptr<SimGpsReceiver>, std::error_code> create(
      boost::asio::io_context& io, GpsReceiverOptions options, BoatTrajectory trajectory);

  void start();  // the first epoch now, then one per period
  void stop();
  void set_fix(bool has_fix) { generator_.set_fix(has_fix); }

  [[nodiscard]] PtyEndpoint& endpoint() { return *endpoint_; }
  [[nodiscard]] UartLine& line() { return line_; }
  [[nodiscard]] GpsSentenceGenerator& generator() { return generator_; }
  [[nodiscard]] std::uint64_t epochs() const { return epochs_; }

  SimGpsReceiver(boost::asio::io_context& io, GpsReceiverOptions options, BoatTrajectory trajectory,
                 std::unique_ptr<PtyEndpoint> endpoint);

 private:
  void tick();

  GpsReceiverOptions options_;
  std::unique_ptr<PtyEndpoint> endpoint_;
  UartLine line_;
  GpsSentenceGenerator generator_;
  boost::asio::steady_timer timer_;
  std::chrono::steady_clock::time_point started_;
  std::uint64_t epochs_ = 0;
  bool running_ = false;
};

}  // namespace cavemap::sim
