// VideoRay Cockpit's "Data Export" sentences (docs/protocols/videoray.md, "Cockpit Data Export"):
// the Pro 4's depth, heading, attitude and water temperature, already decoded by Cockpit, as
// NMEA-style text.
#include <cmath>

#include <fmt/format.h>

#include "sentences.hpp"

namespace cavemap::protocol::nmea::detail {
namespace {

RovTelemetry make_telemetry(RxTime t) {
  RovTelemetry r;
  r.time = t;
  r.source = "cockpit";
  return r;
}

double wrap_360(double deg) {
  const double w = std::fmod(deg, 360.0);
  return w < 0.0 ? w + 360.0 : w;
}

// An E/W-signed angle at i with its letter at i + 1 (HDG's deviation and variation).
std::optional<double> signed_angle(const FieldReader& f, std::size_t i, std::string_view what) {
  const auto v = f.number(i, what, 0.0, 180.0);
  const auto dir = f.letter(i + 1, "direction", "EW");
  if (v && !dir) f.fail(i + 1, "direction", "empty; E or W expected after a value");
  if (!v) return std::nullopt;
  return *dir == 'W' ? -*v : *v;
}

}  // namespace

RovTelemetry decode_vrdpt(const Sentence& s, RxTime t) {
  require_fields(s, 1);
  const FieldReader f(s);
  RovTelemetry r = make_telemetry(t);
  // The ROV's depth. The offset field is read (and checked) but not applied: Cockpit does not
  // document whether its depth already includes it (docs/gps-tether.md).
  r.depth_m = f.number(0, "depth", -100.0, 12000.0);
  f.number(1, "offset");
  return r;
}

RovTelemetry decode_vrhdg(const Sentence& s, RxTime t) {
  require_fields(s, 1);
  const FieldReader f(s);
  RovTelemetry r = make_telemetry(t);
  // HDG: sensor heading; + deviation = magnetic heading; + variation = true heading.
  const auto sensor = f.number(0, "heading", 0.0, 360.0);
  const auto deviation = signed_angle(f, 1, "deviation");
  const auto variation = signed_angle(f, 3, "variation");
  if (sensor) {
    r.heading_mag_deg = wrap_360(*sensor + deviation.value_or(0.0));
    if (variation) r.heading_true_deg = wrap_360(*r.heading_mag_deg + *variation);
  }
  return r;
}

RovTelemetry decode_vrmtw(const Sentence& s, RxTime t) {
  require_fields(s, 1);
  const FieldReader f(s);
  RovTelemetry r = make_telemetry(t);
  const auto temp = f.number(0, "temperature", -100.0, 200.0);
  const auto unit = f.letter(1, "unit", "CF");
  if (temp) r.water_temp_c = unit == 'F' ? (*temp - 32.0) * 5.0 / 9.0 : *temp;
  return r;
}

RovTelemetry decode_pvrnd(const Sentence& s, RxTime t) {
  // $PVRND,mm/dd/yyyy,hh:mm:ss.s,depth,heading,pitch,roll. The documentation prints the last
  // field as "p.p.r.r": five fields with pitch and roll joined are accepted too.
  if (s.fields.size() != 5 && s.fields.size() != 6) {
    throw FieldError(fmt::format("PVRND: {} fields, 5 or 6 expected", s.fields.size()));
  }
  const FieldReader f(s);
  RovTelemetry r = make_telemetry(t);
  r.depth_m = f.number(2, "depth", -100.0, 12000.0);
  if (auto h = f.number(3, "heading", 0.0, 360.0)) r.heading_mag_deg = *h;
  if (s.fields.size() == 6) {
    r.pitch_deg = f.number(4, "pitch", -180.0, 180.0);
    r.roll_deg = f.number(5, "roll", -180.0, 180.0);
    return r;
  }
  const std::string_view joined = f.raw(4);
  if (joined.empty()) return r;
  // "p.p.r.r": split after the second dot-separated part.
  const std::size_t first = joined.find('.');
  const std::size_t second = first == std::string_view::npos ? first : joined.find('.', first + 1);
  const auto pitch =
      second == std::string_view::npos ? std::nullopt : parse_decimal(joined.substr(0, second));
  const auto roll =
      second == std::string_view::npos ? std::nullopt : parse_decimal(joined.substr(second + 1));
  if (!pitch || !roll || std::abs(*pitch) > 180.0 || std::abs(*roll) > 180.0) {
    f.fail(4, "pitch.roll", fmt::format("\"{}\" is not p.p.r.r", joined));
  }
  r.pitch_deg = pitch;
  r.roll_deg = roll;
  return r;
}

}  // namespace cavemap::protocol::nmea::detail
