#include "cavemap/sim/smart_tether.hpp"

#include <cmath>
#include <numbers>

#include <GeographicLib/LocalCartesian.hpp>

#include "cavemap/protocol/nmea/encoder.hpp"

namespace cavemap::sim {
namespace {

constexpr double kDegToRad = std::numbers::pi / 180.0;

}  // namespace

TetherSentenceGenerator::TetherSentenceGenerator(SmartTetherOptions options, BoatTrajectory boat,
                                                 RovTrajectory rov)
    : options_(options), boat_(std::move(boat)), rov_(std::move(rov)), rng_(options.seed) {}

std::string TetherSentenceGenerator::sentence(double t) {
  truth_ = rov_(t);
  const BoatState boat = boat_(t);
  const double range = std::sqrt(truth_.north_m * truth_.north_m + truth_.east_m * truth_.east_m +
                                 truth_.down_m * truth_.down_m);
  sigma_ = options_.base_error_m + options_.error_per_metre * range;
  // Gauss-Markov errors with a stationary sigma that follows the distance.
  std::normal_distribution<double> n01(0.0, 1.0);
  const double dt = last_t_ < 0.0 ? 0.0 : t - last_t_;
  const double a = last_t_ < 0.0 ? 0.0 : std::exp(-dt / options_.error_tau_s);
  const double k = sigma_ * std::sqrt(1.0 - a * a);
  err_n_ = a * err_n_ + k * n01(rng_);
  err_e_ = a * err_e_ + k * n01(rng_);
  err_d_ = a * err_d_ + k * n01(rng_);
  last_t_ = t;
  const double n = truth_.north_m + err_n_;
  const double e = truth_.east_m + err_e_;
  const double d = truth_.down_m + err_d_;

  const std::int64_t tod = (options_.start_tod_ms + std::llround(t * 1000.0)) % kDayMs;
  if (options_.mode == SmartTetherOptions::Mode::absolute) {
    protocol::GnssFix fix;
    fix.talker = "GP";  // KCF's software says GP, like the boat's GPS: keyed by port, not talker
    fix.utc = protocol::UtcTimeOfDay{tod};
    if (solution_) {
      // ROV = boat reference point + offset, on the WGS84 ellipsoid (docs/protocols/nmea-kcf.md,
      // "From boat fix and tether offset to the ROV").
      const double h_boat = boat.alt_msl_m + boat.geoid_sep_m;
      GeographicLib::LocalCartesian enu(boat.lat_deg, boat.lon_deg, h_boat);
      double lat = 0.0, lon = 0.0, h = 0.0;
      enu.Reverse(e, n, -d, lat, lon, h);
      fix.lat_deg = lat;
      fix.lon_deg = lon;
      fix.quality = options_.gga_quality;
      fix.valid = true;
      fix.satellites = 0;
      fix.alt_msl_m = h - boat.geoid_sep_m;
      fix.geoid_sep_m = boat.geoid_sep_m;
    } else {
      fix.quality = 0;
    }
    return protocol::nmea::encode_gga(fix, protocol::nmea::Style{2, 5, 1, 2});
  }

  protocol::TetherOffset o;
  o.utc = protocol::UtcTimeOfDay{tod};
  o.frame = options_.frame;
  o.valid = solution_;
  // Into the sentence's frame (the inverse of docs/protocols/nmea-kcf.md, "From boat fix and tether
  // offset to the ROV" step 1).
  double x = n, y = e;
  if (options_.frame == 'M') {
    const double D = options_.declination_deg * kDegToRad;
    x = n * std::cos(D) + e * std::sin(D);
    y = -n * std::sin(D) + e * std::cos(D);
  } else if (options_.frame == 'B') {
    const double psi = boat.heading_deg * kDegToRad;
    x = n * std::cos(psi) + e * std::sin(psi);
    y = -n * std::sin(psi) + e * std::cos(psi);
  }
  o.dn_m = x;
  o.de_m = y;
  o.dd_m = d;
  return protocol::nmea::encode_pkcfr(o);
}

tl::expected<std::unique_ptr<SimSmartTether>, std::error_code> SimSmartTether::create(
    boost::asio::io_context& io, SmartTetherOptions options, BoatTrajectory boat,
    RovTrajectory rov) {
  auto endpoint = PtyEndpoint::create(io, {options.link, 0, 1 << 16});
  if (!endpoint) return tl::unexpected(endpoint.error());
  return std::make_unique<SimSmartTether>(io, std::move(options), std::move(boat), std::move(rov),
                                          std::move(*endpoint));
}

SimSmartTether::SimSmartTether(boost::asio::io_context& io, SmartTetherOptions options,
                               BoatTrajectory boat, RovTrajectory rov,
                               std::unique_ptr<PtyEndpoint> endpoint)
    : options_(options),
      endpoint_(std::move(endpoint)),
      line_(io, *endpoint_, options.baud, options.seed ^ 0xA5A5),
      generator_(options, std::move(boat), std::move(rov)),
      timer_(io) {}

void SimSmartTether::start() {
  if (running_) return;
  running_ = true;
  started_ = std::chrono::steady_clock::now();
  tick();
}

void SimSmartTether::stop() {
  running_ = false;
  timer_.cancel();
}

void SimSmartTether::tick() {
  if (!running_) return;
  const double t =
      static_cast<double>(sentences_) * std::chrono::duration<double>(options_.period).count();
  const std::string s = generator_.sentence(t);
  if (endpoint_->connected()) line_.write(s);
  ++sentences_;
  timer_.expires_at(started_ + options_.period * static_cast<long>(sentences_));
  timer_.async_wait([this](boost::system::error_code ec) {
    if (!ec) tick();
  });
}

}  // namespace cavemap::sim
