// GNSS sentences (docs/protocols/nmea-kcf.md, "Sentences"; field lists after gpsd's NMEA.adoc and
// marnav).
#include <fmt/format.h>

#include "cavemap/protocol/nmea/decoder.hpp"
#include "sentences.hpp"

namespace cavemap::protocol::nmea::detail {
namespace {

// FAA mode letters (NMEA 2.3+): autonomous, differential, estimated, float RTK, manual,
// not valid, precise, RTK, simulator.
constexpr std::string_view kFaaModes = "ADEFMNPRS";

std::optional<double> speed_from_knots(const FieldReader& f, std::size_t i) {
  const auto knots = f.number(i, "speed over ground, knots", 0.0, 1e5);
  if (!knots) return std::nullopt;
  return *knots * kMetresPerSecondPerKnot;
}

GnssFix make_fix(const Sentence& s, RxTime t) {
  GnssFix fix;
  fix.time = t;
  fix.sentence = std::string(s.type);
  fix.talker = std::string(s.talker);
  return fix;
}

}  // namespace

void require_fields(const Sentence& s, std::size_t n) {
  if (s.fields.size() < n) {
    throw FieldError(
        fmt::format("{}: {} fields, at least {} expected", s.type, s.fields.size(), n));
  }
}

GnssFix decode_gga(const Sentence& s, RxTime t) {
  require_fields(s, 6);
  const FieldReader f(s);
  GnssFix fix = make_fix(s, t);
  fix.utc = f.time(0);
  fix.lat_deg = f.latitude(1);
  fix.lon_deg = f.longitude(3);
  fix.quality = f.integer(5, "quality", 0, 9);
  fix.valid = fix.quality.value_or(0) > 0;
  fix.satellites = f.integer(6, "satellites used", 0, 999);
  fix.hdop = f.number(7, "HDOP", 0.0, 1e4);
  fix.alt_msl_m = f.number(8, "altitude", -1e5, 1e7);
  f.letter(9, "altitude unit", "M");
  fix.geoid_sep_m = f.number(10, "geoid separation", -1e4, 1e4);
  f.letter(11, "geoid separation unit", "M");
  return fix;
}

GnssFix decode_rmc(const Sentence& s, RxTime t) {
  require_fields(s, 9);
  const FieldReader f(s);
  GnssFix fix = make_fix(s, t);
  fix.utc = f.time(0);
  const auto status = f.letter(1, "status", "AV");
  fix.lat_deg = f.latitude(2);
  fix.lon_deg = f.longitude(4);
  fix.speed_mps = speed_from_knots(f, 6);
  fix.course_deg = f.number(7, "course over ground", 0.0, 360.0);
  fix.date = f.date_ddmmyy(8);
  // Magnetic variation, east positive. A value without its E/W letter has no sign: dropped
  // rather than guessed (it turns the ROV's compass into true heading).
  const auto var = f.number(9, "magnetic variation", 0.0, 180.0);
  const auto var_dir = f.letter(10, "magnetic variation direction", "EW");
  if (var && var_dir) fix.magvar_deg = *var_dir == 'W' ? -*var : *var;
  fix.mode = f.letter(11, "FAA mode", kFaaModes);
  fix.valid = status == 'A' && fix.mode != 'N';
  return fix;
}

GnssFix decode_gll(const Sentence& s, RxTime t) {
  require_fields(s, 4);
  const FieldReader f(s);
  GnssFix fix = make_fix(s, t);
  fix.lat_deg = f.latitude(0);
  fix.lon_deg = f.longitude(2);
  fix.utc = f.time(4);
  const auto status = f.letter(5, "status", "AV");
  fix.mode = f.letter(6, "FAA mode", kFaaModes);
  // NMEA 1.5 GLL has no status: a position is then its own evidence.
  fix.valid = (status ? status == 'A' : fix.lat_deg.has_value()) && fix.mode != 'N';
  return fix;
}

GnssDop decode_gsa(const Sentence& s, RxTime t) {
  require_fields(s, 2);
  const FieldReader f(s);
  GnssDop d;
  d.time = t;
  d.talker = std::string(s.talker);
  d.selection = f.letter(0, "selection mode", "AM").value_or('A');
  d.fix_type = f.integer(1, "fix type", 1, 3).value_or(1);
  for (std::size_t i = 2; i < 14; ++i) {
    if (auto prn = f.integer(i, "PRN", 0, 999)) d.prns.push_back(*prn);
  }
  d.pdop = f.number(14, "PDOP", 0.0, 1e4);
  d.hdop = f.number(15, "HDOP", 0.0, 1e4);
  d.vdop = f.number(16, "VDOP", 0.0, 1e4);
  return d;
}

GnssSatellites decode_gsv(const Sentence& s, RxTime t) {
  require_fields(s, 3);
  const FieldReader f(s);
  GnssSatellites g;
  g.time = t;
  g.talker = std::string(s.talker);
  g.total_sentences = f.integer(0, "number of sentences", 1, 99).value_or(0);
  g.sentence_number = f.integer(1, "sentence number", 1, 99).value_or(0);
  g.in_view = f.integer(2, "satellites in view", 0, 999).value_or(0);
  if (g.sentence_number > g.total_sentences) {
    f.fail(1, "sentence number",
           fmt::format("{} of only {}", g.sentence_number, g.total_sentences));
  }
  // Groups of four from field 4; NMEA 4.10 appends one signal-ID field after the last group.
  std::size_t end = s.fields.size();
  if ((end - 3) % 4 == 1) --end;
  for (std::size_t i = 3; i < end; i += 4) {
    const auto prn = f.integer(i, "PRN", 0, 999);
    if (!prn) continue;  // an empty slot
    GnssSatellite sat;
    sat.prn = *prn;
    sat.elevation_deg = f.integer(i + 1, "elevation", -90, 90);
    sat.azimuth_deg = f.integer(i + 2, "azimuth", 0, 360);
    sat.snr_db = f.integer(i + 3, "SNR", 0, 99);
    g.satellites.push_back(sat);
  }
  return g;
}

GnssVelocity decode_vtg(const Sentence& s, RxTime t) {
  require_fields(s, 1);
  const FieldReader f(s);
  GnssVelocity v;
  v.time = t;
  v.talker = std::string(s.talker);
  // The pre-2.3 form has no unit letters: $--VTG,cog,cogm,sog,kmh (docs/protocols/nmea-kcf.md,
  // "Sentences").
  const bool old_form = s.fields.size() == 4 && s.field(1) != "T";
  if (old_form) {
    v.course_true_deg = f.number(0, "course, true", 0.0, 360.0);
    v.course_mag_deg = f.number(1, "course, magnetic", 0.0, 360.0);
    v.speed_mps = speed_from_knots(f, 2);
    if (!v.speed_mps) {
      if (auto kmh = f.number(3, "speed, km/h", 0.0, 2e5))
        v.speed_mps = *kmh * kMetresPerSecondPerKmh;
    }
    return v;
  }
  v.course_true_deg = f.number(0, "course, true", 0.0, 360.0);
  f.letter(1, "unit", "T");
  v.course_mag_deg = f.number(2, "course, magnetic", 0.0, 360.0);
  f.letter(3, "unit", "M");
  v.speed_mps = speed_from_knots(f, 4);
  f.letter(5, "unit", "N");
  const auto kmh = f.number(6, "speed, km/h", 0.0, 2e5);
  f.letter(7, "unit", "K");
  if (!v.speed_mps && kmh) v.speed_mps = *kmh * kMetresPerSecondPerKmh;
  v.mode = f.letter(8, "FAA mode", kFaaModes);
  return v;
}

std::optional<GnssHeading> decode_hdt(const Sentence& s, RxTime t) {
  require_fields(s, 1);
  const FieldReader f(s);
  const auto h = f.number(0, "heading", 0.0, 360.0);
  f.letter(1, "unit", "T");
  if (!h) return std::nullopt;  // a gyro that has not settled sends an empty heading
  return GnssHeading{t, std::string(s.talker), *h};
}

GnssDateTime decode_zda(const Sentence& s, RxTime t) {
  require_fields(s, 4);
  const FieldReader f(s);
  GnssDateTime z;
  z.time = t;
  z.talker = std::string(s.talker);
  z.utc = f.time(0);
  const auto day = f.integer(1, "day", 1, 31);
  const auto month = f.integer(2, "month", 1, 12);
  const auto year = f.integer(3, "year", 1980, 9999);
  if (day && month && year) z.date = UtcDate{*year, *month, *day};
  z.zone_hours = f.integer(4, "local zone hours", -13, 13);
  z.zone_minutes = f.integer(5, "local zone minutes", -59, 59);
  return z;
}

GnssErrorStats decode_gst(const Sentence& s, RxTime t) {
  require_fields(s, 1);
  const FieldReader f(s);
  GnssErrorStats e;
  e.time = t;
  e.talker = std::string(s.talker);
  e.utc = f.time(0);
  e.rms = f.number(1, "RMS", 0.0, 1e7);
  e.semi_major_m = f.number(2, "semi-major axis", 0.0, 1e7);
  e.semi_minor_m = f.number(3, "semi-minor axis", 0.0, 1e7);
  e.orientation_deg = f.number(4, "orientation", 0.0, 360.0);
  e.sd_lat_m = f.number(5, "latitude error", 0.0, 1e7);
  e.sd_lon_m = f.number(6, "longitude error", 0.0, 1e7);
  e.sd_alt_m = f.number(7, "altitude error", 0.0, 1e7);
  return e;
}

TetherOffset decode_pkcfr(const Sentence& s, RxTime t) {
  // The sentence is cavemap's own (docs/protocols/nmea-kcf.md, "$PKCFR"): exactly five fields,
  // strictly checked.
  if (s.text.size() + 2 > kMaxPkcfrLength) {
    throw FieldError(fmt::format("PKCFR: {} characters with CR LF, more than {}", s.text.size() + 2,
                                 kMaxPkcfrLength));
  }
  if (s.fields.size() != 5) {
    throw FieldError(fmt::format("PKCFR: {} fields, 5 expected", s.fields.size()));
  }
  const FieldReader f(s);
  TetherOffset o;
  o.time = t;
  o.utc = f.time(0);
  const auto dn = f.number(1, "dN");
  const auto de = f.number(2, "dE");
  const auto dd = f.number(3, "dD");
  const auto frame = f.letter(4, "frame", "TMB");
  if (!frame) f.fail(4, "frame", "empty; T, M or B expected");
  o.frame = *frame;
  const int present = int{dn.has_value()} + int{de.has_value()} + int{dd.has_value()};
  if (present != 0 && present != 3) {
    throw FieldError("PKCFR: dN, dE and dD must be all present or all empty");
  }
  o.valid = present == 3;
  if (o.valid) {
    o.dn_m = *dn;
    o.de_m = *de;
    o.dd_m = *dd;
  }
  return o;
}

}  // namespace cavemap::protocol::nmea::detail
