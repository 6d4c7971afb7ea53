#include "cavemap/protocol/nmea/position_report.hpp"

#include <algorithm>
#include <cmath>

#include "cavemap/protocol/nmea/encoder.hpp"

namespace cavemap::protocol::nmea {
namespace {

constexpr int kEstimatedQuality = 6;  // GGA: estimated (dead reckoning)
constexpr char kEstimatedMode = 'E';  // RMC/GLL FAA mode: estimated
constexpr double kMaxHdop = 99.99;    // what two integer digits hold

Style report_style() {
  Style s;
  s.time_decimals = 2;
  s.minute_decimals = 6;
  s.dop_decimals = 2;
  s.altitude_decimals = 2;
  s.error_decimals = 2;
  return s;
}

}  // namespace

bool valid_talker(std::string_view talker) {
  return talker.size() == 2 &&
         std::all_of(talker.begin(), talker.end(), [](char c) { return c >= 'A' && c <= 'Z'; });
}

std::vector<std::string> encode_position_report(const PositionReport& r,
                                                const PositionSentences& which) {
  const Style style = report_style();
  GnssFix fix;
  fix.talker = which.talker;
  fix.utc = r.utc;
  fix.date = r.date;
  fix.valid = true;
  fix.lat_deg = r.lat_deg;
  fix.lon_deg = r.lon_deg;
  fix.quality = kEstimatedQuality;
  fix.satellites = std::clamp(r.sources, 0, 99);
  if (which.sigma_per_hdop_m > 0.0 && std::isfinite(r.sigma_horizontal_m)) {
    fix.hdop = std::min(kMaxHdop, r.sigma_horizontal_m / which.sigma_per_hdop_m);
  }
  fix.alt_msl_m = r.height_msl_m;
  fix.geoid_sep_m = r.geoid_sep_m;
  fix.mode = kEstimatedMode;

  std::vector<std::string> out;
  if (which.gga) out.push_back(encode_gga(fix, style));
  if (which.rmc) out.push_back(encode_rmc(fix, style));
  if (which.hdt && r.heading_deg) {
    double h = std::fmod(*r.heading_deg, 360.0);
    if (h < 0.0) h += 360.0;
    // 359.996 would print as 360.00: a heading is in [0, 360).
    if (std::round(h * 100.0) >= 36000.0) h = 0.0;
    out.push_back(encode_hdt(GnssHeading{{}, which.talker, h}));
  }
  if (which.gst) {
    GnssErrorStats e;
    e.talker = which.talker;
    e.utc = r.utc;
    e.semi_major_m = r.sigma_horizontal_m;
    e.semi_minor_m = r.sigma_horizontal_m;
    e.orientation_deg = 0.0;
    e.sd_lat_m = r.sigma_horizontal_m;
    e.sd_lon_m = r.sigma_horizontal_m;
    e.sd_alt_m = r.sigma_vertical_m;
    out.push_back(encode_gst(e, style));
  }
  return out;
}

}  // namespace cavemap::protocol::nmea
