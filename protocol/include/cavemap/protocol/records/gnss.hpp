#pragma once
// Positions, headings and receiver status from NMEA 0183 (docs/protocols/nmea-kcf.md), from gpsd's
// JSON, and the Smart Tether's offsets. One record type per kind of fact, not per sentence:
// GGA, RMC and GLL all give a GnssFix, and absent fields stay empty rather than zero.

#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "cavemap/protocol/common/rx_time.hpp"

namespace cavemap::protocol {

struct UtcTimeOfDay {
  std::int64_t ms = 0;  // milliseconds since 00:00:00 UTC
  friend bool operator==(const UtcTimeOfDay&, const UtcTimeOfDay&) = default;
};
struct UtcDate {
  int year = 0, month = 0, day = 0;
  friend bool operator==(const UtcDate&, const UtcDate&) = default;
};

struct GnssFix {
  RxTime time;
  std::string sentence;  // "GGA", "RMC", "GLL", "TPV" (gpsd)
  std::string talker;    // "GP", "GN", ...
  std::optional<UtcTimeOfDay> utc;
  std::optional<UtcDate> date;
  bool valid = false;  // GGA quality > 0, RMC/GLL status A, TPV mode >= 2
  std::optional<double> lat_deg;
  std::optional<double> lon_deg;
  std::optional<int> quality;  // GGA: 0 none, 1 GPS, 2 DGPS, 4 RTK, 5 float, 6 estimated, ...
  std::optional<int> satellites;
  std::optional<double> hdop;
  std::optional<double> alt_msl_m;
  std::optional<double> geoid_sep_m;  // ellipsoidal height = alt_msl + geoid_sep
  std::optional<double> speed_mps;
  std::optional<double> course_deg;  // over ground, true
  std::optional<double> magvar_deg;  // east positive
  std::optional<char> mode;          // FAA mode letter (NMEA 2.3+)
};

struct GnssHeading {  // HDT, gpsd ATT
  RxTime time;
  std::string talker;
  double true_deg = 0.0;
};

struct GnssSatellite {
  int prn = 0;
  std::optional<int> elevation_deg;
  std::optional<int> azimuth_deg;
  std::optional<int> snr_db;
};

struct GnssSatellites {  // one GSV sentence
  RxTime time;
  std::string talker;
  int total_sentences = 0;
  int sentence_number = 0;
  int in_view = 0;
  std::vector<GnssSatellite> satellites;
};

struct GnssDop {  // GSA
  RxTime time;
  std::string talker;
  char selection = 'A';  // M manual, A automatic
  int fix_type = 1;      // 1 none, 2 = 2-D, 3 = 3-D
  std::vector<int> prns;
  std::optional<double> pdop, hdop, vdop;
};

struct GnssVelocity {  // VTG
  RxTime time;
  std::string talker;
  std::optional<double> course_true_deg;
  std::optional<double> course_mag_deg;
  std::optional<double> speed_mps;
  std::optional<char> mode;
};

struct GnssDateTime {  // ZDA
  RxTime time;
  std::string talker;
  std::optional<UtcTimeOfDay> utc;
  std::optional<UtcDate> date;
  std::optional<int> zone_hours, zone_minutes;
};

struct GnssErrorStats {  // GST
  RxTime time;
  std::string talker;
  std::optional<UtcTimeOfDay> utc;
  std::optional<double> rms, semi_major_m, semi_minor_m, orientation_deg;
  std::optional<double> sd_lat_m, sd_lon_m, sd_alt_m;
};

// $PKCFR (docs/protocols/nmea-kcf.md, "$PKCFR"): the ROV relative to the tether's topside reference
// point.
struct TetherOffset {
  RxTime time;
  std::optional<UtcTimeOfDay> utc;
  bool valid = false;  // false: the tether reported "no solution" (empty fields)
  double dn_m = 0.0;   // T/M: north, B: forward
  double de_m = 0.0;   // T/M: east,  B: starboard
  double dd_m = 0.0;   // down, positive
  char frame = 'T';    // 'T' true north, 'M' magnetic north, 'B' boat body
};

}  // namespace cavemap::protocol
