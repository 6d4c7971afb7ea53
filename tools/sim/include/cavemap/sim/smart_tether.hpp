#pragma once
// A simulated KCF Smart Tether output on a pseudo-terminal (docs/protocols/nmea-kcf.md, "KCF Smart
// Tether", "$PKCFR"): about 5 Hz, with an error that grows with the ROV's distance from the topside
// reference point (the nodes' orientation errors add up along the tether), in either mode:
//
//   absolute: KCF's $GPGGA of the ROV's position (the offset resolved around the boat's fix),
//   relative: $PKCFR offsets in frame T (true north), M (magnetic north) or B (boat body).
//
// Encoded with the production encoders; the boat and the ROV follow trajectories.

#include <chrono>
#include <cstdint>
#include <filesystem>
#include <memory>
#include <random>
#include <string>

#include <boost/asio/io_context.hpp>
#include <boost/asio/steady_timer.hpp>
#include <tl/expected.hpp>

#include "cavemap/protocol/records/gnss.hpp"
#include "cavemap/sim/pty_endpoint.hpp"
#include "cavemap/sim/trajectory.hpp"
#include "cavemap/sim/uart_line.hpp"

namespace cavemap::sim {

struct SmartTetherOptions {
  enum class Mode { absolute, relative };
  Mode mode = Mode::absolute;
  char frame = 'T';  // relative mode: T, M or B
  std::filesystem::path link;
  unsigned baud = 4800;
  std::chrono::milliseconds period{200};  // "more than 5 times per second" (Smart Tether FAQ)
  // 1-sigma error per axis: a floor plus a share of the distance; 0.3 m + 2 % gives about the
  // FAQ's "better than 5-foot" (1.5 m) at 60 m of tether.
  double base_error_m = 0.3;
  double error_per_metre = 0.02;
  double error_tau_s = 5.0;      // correlation time: node errors change slowly
  double declination_deg = 0.0;  // frame M: magnetic north = true north - declination (E +)
  int gga_quality = 6;  // absolute mode: 6, estimated; KCF may send 1 (docs/protocols/nmea-kcf.md,
                        // "KCF Smart Tether")
  std::uint64_t seed = 2;
  protocol::UtcDate start_date{2024, 3, 11};
  std::int64_t start_tod_ms = 14 * 3600 * 1000;
};

// One sentence per call: pure, for tests and golden files.
class TetherSentenceGenerator {
 public:
  TetherSentenceGenerator(SmartTetherOptions options, BoatTrajectory boat, RovTrajectory rov);
  [[nodiscard]] std::string sentence(double t_s);
  // The true offset (T frame) and the 1-sigma error of the last sentence.
  [[nodiscard]] const RovOffset& last_truth() const { return truth_; }
  [[nodiscard]] double last_sigma_m() const { return sigma_; }
  void set_solution(bool ok) { solution_ = ok; }  // false: "no solution" (empty fields)

 private:
  SmartTetherOptions options_;
  BoatTrajectory boat_;
  RovTrajectory rov_;
  std::mt19937_64 rng_;
  double err_n_ = 0.0, err_e_ = 0.0, err_d_ = 0.0;
  double last_t_ = -1.0;
  double sigma_ = 0.0;
  RovOffset truth_;
  bool solution_ = true;
};

class SimSmartTether {
 public:
  static tl::expected<std::unique_ptr<SimSmartTether>, std::error_code> create(
      boost::asio::io_context& io, SmartTetherOptions options, BoatTrajectory boat,
      RovTrajectory rov);

  void start();
  void stop();
  [[nodiscard]] PtyEndpoint& endpoint() { return *endpoint_; }
  [[nodiscard]] TetherSentenceGenerator& generator() { return generator_; }
  [[nodiscard]] std::uint64_t sentences() const { return sentences_; }

  SimSmartTether(boost::asio::io_context& io, SmartTetherOptions options, BoatTrajectory boat,
                 RovTrajectory rov, std::unique_ptr<PtyEndpoint> endpoint);

 private:
  void tick();

  SmartTetherOptions options_;
  std::unique_ptr<PtyEndpoint> endpoint_;
  UartLine line_;
  TetherSentenceGenerator generator_;
  boost::asio::steady_timer timer_;
  std::chrono::steady_clock::time_point started_;
  std::uint64_t sentences_ = 0;
  bool running_ = false;
};

}  // namespace cavemap::sim
