#pragma once
// The ROV's estimated position as NMEA 0183 sentences, for chart plotters and gpsd
// (docs/georeferencing.md, "Live: NMEA 0183"): what cavemapd's NMEA output sends.
//
// The estimate is not a satellite fix, and the sentences say so: GGA fix quality 6
// ("estimated", dead reckoning) and RMC/GLL mode E, which gpsd reports as status DR. The
// GGA's "satellites in use" field carries the number of sources in the estimate, its HDOP the
// horizontal sigma over the sigma per HDOP unit of the GPS model, and its altitude the ROV's
// height above mean sea level (minus its depth). GST carries the 1-sigma errors themselves.
// Positions go out with 6 decimals of arc minutes (1.9 mm) and altitudes with 2 (1 cm), so
// a reader gets the estimate to well under a centimetre and every sentence stays within
// NMEA's 82 characters.

#include <optional>
#include <string>
#include <vector>

#include "cavemap/protocol/records/gnss.hpp"

namespace cavemap::protocol::nmea {

struct PositionReport {
  UtcDate date;
  UtcTimeOfDay utc;
  double lat_deg = 0.0;  // WGS84
  double lon_deg = 0.0;
  double height_msl_m = 0.0;          // up from mean sea level: minus the ROV's depth
  std::optional<double> geoid_sep_m;  // the ellipsoid's height under mean sea level, if known
  std::optional<double> heading_deg;  // true; HDT is left out without it
  double sigma_horizontal_m = 0.0;    // 1 sigma, per horizontal axis
  double sigma_vertical_m = 0.0;
  int sources = 0;  // the estimate's inputs (docs/georeferencing.md)
};

struct PositionSentences {
  std::string talker = "IN";  // integrated navigation
  bool gga = true, rmc = true, hdt = true, gst = true;
  // The GPS model's sigma per HDOP unit (pose.boat.gps_sigma_m): GGA's HDOP is
  // sigma_horizontal_m / this, the HDOP a receiver with that error would report.
  double sigma_per_hdop_m = 2.5;
};

// In the order GGA, RMC, HDT, GST (those enabled), each "$...*hh\r\n".
[[nodiscard]] std::vector<std::string> encode_position_report(const PositionReport& report,
                                                              const PositionSentences& which);

// Whether `talker` is a usable NMEA talker ID: two upper-case letters.
[[nodiscard]] bool valid_talker(std::string_view talker);

}  // namespace cavemap::protocol::nmea
