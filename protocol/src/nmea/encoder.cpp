#include "cavemap/protocol/nmea/encoder.hpp"

#include <cmath>

#include <fmt/format.h>

#include "cavemap/protocol/nmea/decoder.hpp"
#include "cavemap/protocol/nmea/framer.hpp"

namespace cavemap::protocol::nmea {
namespace {

std::string time_field(const std::optional<UtcTimeOfDay>& t, int decimals) {
  if (!t) return {};
  const std::int64_t ms = t->ms;
  std::string s =
      fmt::format("{:02}{:02}{:02}", ms / 3'600'000, (ms / 60'000) % 60, (ms / 1000) % 60);
  if (decimals > 0) {
    const std::string frac = fmt::format("{:03}", ms % 1000);
    s += '.';
    for (int i = 0; i < decimals; ++i) s += i < 3 ? frac[static_cast<std::size_t>(i)] : '0';
  }
  return s;
}

std::string date_field(const std::optional<UtcDate>& d) {
  if (!d) return {};
  return fmt::format("{:02}{:02}{:02}", d->day, d->month, d->year % 100);
}

// ddmm.mmmm,N (degree_digits 2) or dddmm.mmmm,E (3).
std::string coordinate(const std::optional<double>& deg, int degree_digits, int decimals,
                       char positive, char negative) {
  if (!deg) return ",";
  const double a = std::abs(*deg);
  const double scale = std::pow(10.0, decimals);
  // Round in minutes first, so 59.99999... never prints as 60 minutes.
  auto total = static_cast<std::int64_t>(std::llround(a * 60.0 * scale));
  const std::int64_t per_degree = 60 * static_cast<std::int64_t>(std::llround(scale));
  const std::int64_t d = total / per_degree;
  total -= d * per_degree;
  const double minutes = static_cast<double>(total) / scale;
  return fmt::format("{:0{}}{:0{}.{}f},{}", d, degree_digits, minutes, decimals + 3, decimals,
                     *deg < 0.0 ? negative : positive);
}

std::string num(const std::optional<double>& v, int decimals) {
  return v ? fmt::format("{:.{}f}", *v, decimals) : std::string();
}
std::string num(const std::optional<int>& v, int width = 0) {
  return v ? fmt::format("{:0{}}", *v, width) : std::string();
}
std::string letter(const std::optional<char>& c) {
  return c ? std::string(1, *c) : std::string();
}
std::string knots(const std::optional<double>& mps, int decimals) {
  if (!mps) return {};
  return fmt::format("{:.{}f}", *mps / kMetresPerSecondPerKnot, decimals);
}

}  // namespace

std::string finish(std::string_view body) {
  return fmt::format("${}*{:02X}\r\n", body, checksum(body));
}

std::string encode_gga(const GnssFix& f, const Style& st) {
  return finish(fmt::format(
      "{}GGA,{},{},{},{},{},{},{},M,{},M,,", f.talker, time_field(f.utc, st.time_decimals),
      coordinate(f.lat_deg, 2, st.minute_decimals, 'N', 'S'),
      coordinate(f.lon_deg, 3, st.minute_decimals, 'E', 'W'), num(f.quality), num(f.satellites, 2),
      num(f.hdop, st.dop_decimals), num(f.alt_msl_m, st.altitude_decimals),
      num(f.geoid_sep_m, st.altitude_decimals)));
}

std::string encode_rmc(const GnssFix& f, const Style& st) {
  std::string var = ",";
  if (f.magvar_deg)
    var = fmt::format("{:.1f},{}", std::abs(*f.magvar_deg), *f.magvar_deg < 0 ? 'W' : 'E');
  std::string body = fmt::format(
      "{}RMC,{},{},{},{},{},{},{},{}", f.talker, time_field(f.utc, st.time_decimals),
      f.valid ? 'A' : 'V', coordinate(f.lat_deg, 2, st.minute_decimals, 'N', 'S'),
      coordinate(f.lon_deg, 3, st.minute_decimals, 'E', 'W'), knots(f.speed_mps, st.speed_decimals),
      num(f.course_deg, 2), date_field(f.date), var);
  if (f.mode) body += "," + letter(f.mode);
  return finish(body);
}

std::string encode_gll(const GnssFix& f, const Style& st) {
  std::string body = fmt::format("{}GLL,{},{},{},{}", f.talker,
                                 coordinate(f.lat_deg, 2, st.minute_decimals, 'N', 'S'),
                                 coordinate(f.lon_deg, 3, st.minute_decimals, 'E', 'W'),
                                 time_field(f.utc, st.time_decimals), f.valid ? 'A' : 'V');
  if (f.mode) body += "," + letter(f.mode);
  return finish(body);
}

std::string encode_gsa(const GnssDop& d, const Style& st) {
  std::string body = fmt::format("{}GSA,{},{}", d.talker, d.selection, d.fix_type);
  for (std::size_t i = 0; i < 12; ++i) {
    body += ',';
    if (i < d.prns.size()) body += fmt::format("{:02}", d.prns[i]);
  }
  body += fmt::format(",{},{},{}", num(d.pdop, st.dop_decimals), num(d.hdop, st.dop_decimals),
                      num(d.vdop, st.dop_decimals));
  return finish(body);
}

std::string encode_gsv(const GnssSatellites& g) {
  std::string body =
      fmt::format("{}GSV,{},{},{:02}", g.talker, g.total_sentences, g.sentence_number, g.in_view);
  for (const GnssSatellite& s : g.satellites) {
    body += fmt::format(",{:02},{},{},{}", s.prn, num(s.elevation_deg, 2), num(s.azimuth_deg, 3),
                        num(s.snr_db, 2));
  }
  return finish(body);
}

std::vector<std::string> gsv_set(std::string_view talker,
                                 const std::vector<GnssSatellite>& in_view) {
  constexpr std::size_t kPerSentence =
      4;  // docs/protocols/nmea-kcf.md, "Sentences": 1..4 satellites per GSV
  const std::size_t n =
      std::max<std::size_t>(1, (in_view.size() + kPerSentence - 1) / kPerSentence);
  std::vector<std::string> out;
  for (std::size_t i = 0; i < n; ++i) {
    GnssSatellites g;
    g.talker = std::string(talker);
    g.total_sentences = static_cast<int>(n);
    g.sentence_number = static_cast<int>(i + 1);
    g.in_view = static_cast<int>(in_view.size());
    for (std::size_t k = i * kPerSentence; k < std::min(in_view.size(), (i + 1) * kPerSentence);
         ++k) {
      g.satellites.push_back(in_view[k]);
    }
    out.push_back(encode_gsv(g));
  }
  return out;
}

std::string encode_vtg(const GnssVelocity& v, const Style& st) {
  const std::optional<double> kmh =
      v.speed_mps ? std::optional<double>(*v.speed_mps / kMetresPerSecondPerKmh) : std::nullopt;
  std::string body = fmt::format("{}VTG,{},T,{},M,{},N,{},K", v.talker, num(v.course_true_deg, 2),
                                 num(v.course_mag_deg, 2), knots(v.speed_mps, st.speed_decimals),
                                 num(kmh, st.speed_decimals));
  if (v.mode) body += "," + letter(v.mode);
  return finish(body);
}

std::string encode_hdt(const GnssHeading& h) {
  return finish(fmt::format("{}HDT,{:.2f},T", h.talker, h.true_deg));
}

std::string encode_zda(const GnssDateTime& z, const Style& st) {
  std::string date = ",,";
  if (z.date) date = fmt::format("{:02},{:02},{:04}", z.date->day, z.date->month, z.date->year);
  return finish(fmt::format("{}ZDA,{},{},{},{}", z.talker, time_field(z.utc, st.time_decimals),
                            date, num(z.zone_hours, 2), num(z.zone_minutes, 2)));
}

std::string encode_gst(const GnssErrorStats& e, const Style& st) {
  return finish(fmt::format("{}GST,{},{},{},{},{},{},{},{}", e.talker,
                            time_field(e.utc, st.time_decimals), num(e.rms, st.error_decimals),
                            num(e.semi_major_m, st.error_decimals),
                            num(e.semi_minor_m, st.error_decimals), num(e.orientation_deg, 1),
                            num(e.sd_lat_m, st.error_decimals), num(e.sd_lon_m, st.error_decimals),
                            num(e.sd_alt_m, st.error_decimals)));
}

std::string encode_pkcfr(const TetherOffset& o) {
  if (!o.valid) return finish(fmt::format("PKCFR,{},,,,{}", time_field(o.utc, 2), o.frame));
  return finish(fmt::format("PKCFR,{},{:.2f},{:.2f},{:.2f},{}", time_field(o.utc, 2), o.dn_m,
                            o.de_m, o.dd_m, o.frame));
}

}  // namespace cavemap::protocol::nmea
