#include "cavemap/sim/gps_receiver.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <numbers>

#include "cavemap/protocol/nmea/encoder.hpp"

namespace cavemap::sim {
namespace {

namespace nmea = protocol::nmea;

nmea::Style style_of(GpsModel m) {
  if (m == GpsModel::sirf) return nmea::Style{3, 4, 1, 2};
  return nmea::Style{2, 5, 2, 3};
}

// Days after a date, for a simulation that runs past midnight.
protocol::UtcDate add_days(protocol::UtcDate d, std::int64_t days) {
  static constexpr std::array<int, 12> kDays = {31, 28, 31, 30, 31, 30, 31, 31, 30, 31, 30, 31};
  for (std::int64_t i = 0; i < days; ++i) {
    const bool leap = (d.year % 4 == 0 && d.year % 100 != 0) || d.year % 400 == 0;
    const int in_month =
        kDays[static_cast<std::size_t>(d.month - 1)] + (d.month == 2 && leap ? 1 : 0);
    if (++d.day > in_month) {
      d.day = 1;
      if (++d.month > 12) {
        d.month = 1;
        ++d.year;
      }
    }
  }
  return d;
}

}  // namespace

GpsSentenceGenerator::GpsSentenceGenerator(GpsReceiverOptions options, BoatTrajectory trajectory)
    : options_(std::move(options)), trajectory_(std::move(trajectory)), rng_(options_.seed) {}

std::vector<protocol::GnssSatellite> GpsSentenceGenerator::satellites(double t, int first_prn) {
  // Eight satellites crossing the sky slowly; SNR jitters as on a real receiver.
  std::vector<protocol::GnssSatellite> out;
  std::uniform_int_distribution<int> snr(24, 46);
  for (int i = 0; i < 8; ++i) {
    protocol::GnssSatellite s;
    s.prn = first_prn + i * 3;
    const double phase = i * 0.785 + t / 3600.0;
    s.elevation_deg = static_cast<int>(std::lround(10.0 + 70.0 * std::abs(std::sin(phase))));
    s.azimuth_deg = static_cast<int>(std::lround(std::fmod(i * 45.0 + t / 120.0, 360.0)));
    if (has_fix_) s.snr_db = snr(rng_);
    out.push_back(s);
  }
  return out;
}

void GpsSentenceGenerator::corrupt(std::string& sentence) {
  // One digit changed in transit: the checksum no longer matches.
  std::vector<std::size_t> digits;
  for (std::size_t i = 1; i + 5 < sentence.size(); ++i) {
    if (sentence[i] >= '0' && sentence[i] <= '9') digits.push_back(i);
  }
  if (digits.empty()) return;
  std::uniform_int_distribution<std::size_t> pick(0, digits.size() - 1);
  char& c = sentence[digits[pick(rng_)]];
  c = c == '9' ? '0' : static_cast<char>(c + 1);
  ++corrupted_;
}

std::vector<std::string> GpsSentenceGenerator::epoch(double t) {
  const BoatState truth = trajectory_(t);
  // First-order Gauss-Markov drift: sigma over tau, as a receiver's slow wander.
  const double dt = std::max(0.0, t - last_t_);
  last_t_ = t;
  const double a = std::exp(-dt / options_.drift_tau_s);
  std::normal_distribution<double> n01(0.0, 1.0);
  const double k = options_.drift_sigma_m * std::sqrt(1.0 - a * a);
  drift_n_ = (epochs_ == 0 ? options_.drift_sigma_m * n01(rng_) : a * drift_n_ + k * n01(rng_));
  drift_e_ = (epochs_ == 0 ? options_.drift_sigma_m * n01(rng_) : a * drift_e_ + k * n01(rng_));
  ++epochs_;

  const bool ublox = options_.model == GpsModel::ublox;
  const nmea::Style st = style_of(options_.model);
  const std::string talker = ublox ? "GN" : "GP";
  std::int64_t tod = options_.start_tod_ms + static_cast<std::int64_t>(std::llround(t * 1000.0));
  const protocol::UtcDate date = add_days(options_.start_date, tod / kDayMs);
  tod %= kDayMs;

  protocol::GnssFix fix;
  fix.talker = talker;
  fix.utc = protocol::UtcTimeOfDay{tod};
  fix.date = date;
  fix.valid = has_fix_;
  const auto gps_sats = satellites(t, 2);
  const auto glonass_sats = satellites(t, 65);
  protocol::GnssDop gps_dop;
  gps_dop.talker = talker;
  gps_dop.fix_type = has_fix_ ? 3 : 1;
  protocol::GnssDop glo_dop = gps_dop;
  if (has_fix_) {
    fix.lat_deg = truth.lat_deg + drift_n_ / kMetresPerDegreeLat;
    fix.lon_deg = truth.lon_deg + drift_e_ / (kMetresPerDegreeLat *
                                              std::cos(truth.lat_deg * std::numbers::pi / 180.0));
    fix.quality = 1;
    fix.satellites = ublox ? 14 : 8;
    fix.hdop = ublox ? 0.87 : 1.1;
    fix.alt_msl_m = truth.alt_msl_m;
    fix.geoid_sep_m = truth.geoid_sep_m;
    fix.speed_mps = truth.speed_mps;
    fix.course_deg = truth.course_deg;
    fix.magvar_deg = options_.magvar_deg;
    fix.mode = 'A';
    for (const auto& s : gps_sats) gps_dop.prns.push_back(s.prn);
    for (std::size_t i = 0; i < 6; ++i) glo_dop.prns.push_back(glonass_sats[i].prn);
    gps_dop.pdop = ublox ? 1.52 : 1.8;
    gps_dop.hdop = fix.hdop;
    gps_dop.vdop = ublox ? 1.24 : 1.5;
  } else {
    fix.quality = 0;
    fix.satellites = 0;
    fix.mode = 'N';
    if (ublox) fix.hdop = 99.99;
    if (ublox) gps_dop.pdop = gps_dop.hdop = gps_dop.vdop = 99.99;
  }
  glo_dop.pdop = gps_dop.pdop;
  glo_dop.hdop = gps_dop.hdop;
  glo_dop.vdop = gps_dop.vdop;
  last_fix_ = fix;

  std::vector<std::string> out;
  const auto gsv = [&](std::string_view gsv_talker, const auto& sats) {
    for (auto& s : nmea::gsv_set(gsv_talker, sats)) out.push_back(std::move(s));
  };
  if (ublox) {
    out.push_back(nmea::encode_rmc(fix, st));
    protocol::GnssVelocity v;
    v.talker = talker;
    if (has_fix_) {
      v.course_true_deg = fix.course_deg;
      v.speed_mps = fix.speed_mps;
    }
    v.mode = fix.mode;
    out.push_back(nmea::encode_vtg(v, st));
    out.push_back(nmea::encode_gga(fix, st));
    out.push_back(nmea::encode_gsa(gps_dop, st));
    out.push_back(nmea::encode_gsa(glo_dop, st));
    gsv("GP", gps_sats);
    gsv("GL", glonass_sats);
    out.push_back(nmea::encode_gll(fix, st));
  } else {
    out.push_back(nmea::encode_gga(fix, st));
    out.push_back(nmea::encode_gsa(gps_dop, st));
    if ((epochs_ - 1) % 5 == 0) gsv("GP", gps_sats);  // GSV every fifth second
    out.push_back(nmea::encode_rmc(fix, st));
  }
  std::bernoulli_distribution bad(std::clamp(options_.checksum_error_rate, 0.0, 1.0));
  for (auto& s : out) {
    if (options_.checksum_error_rate > 0.0 && bad(rng_)) corrupt(s);
  }
  return out;
}

tl::expected<std::unique_ptr<SimGpsReceiver>, std::error_code> SimGpsReceiver::create(
    boost::asio::io_context& io, GpsReceiverOptions options, BoatTrajectory trajectory) {
  auto endpoint = PtyEndpoint::create(io, {options.link, 0, 1 << 16});
  if (!endpoint) return tl::unexpected(endpoint.error());
  return std::make_unique<SimGpsReceiver>(io, std::move(options), std::move(trajectory),
                                          std::move(*endpoint));
}

SimGpsReceiver::SimGpsReceiver(boost::asio::io_context& io, GpsReceiverOptions options,
                               BoatTrajectory trajectory, std::unique_ptr<PtyEndpoint> endpoint)
    : options_(options),
      endpoint_(std::move(endpoint)),
      line_(io, *endpoint_, options.baud, options.seed ^ 0x5A5A),
      generator_(std::move(options), std::move(trajectory)),
      timer_(io) {}

void SimGpsReceiver::start() {
  if (running_) return;
  running_ = true;
  started_ = std::chrono::steady_clock::now();
  tick();
}

void SimGpsReceiver::stop() {
  running_ = false;
  timer_.cancel();
}

void SimGpsReceiver::tick() {
  if (!running_) return;
  const double t =
      static_cast<double>(epochs_) * std::chrono::duration<double>(options_.period).count();
  std::string burst;
  for (const auto& s : generator_.epoch(t)) burst += s;
  // A receiver with its cable pulled still computes; nobody hears it.
  if (endpoint_->connected()) line_.write(burst);
  ++epochs_;
  timer_.expires_at(started_ + options_.period * static_cast<long>(epochs_));
  timer_.async_wait([this](boost::system::error_code ec) {
    if (!ec) tick();
  });
}

}  // namespace cavemap::sim
