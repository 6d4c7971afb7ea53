#pragma once
// Records back into NMEA 0183 sentences, for the simulated receivers and tether (tools/sim) and
// for round-trip tests: what the decoder reads, these write. Absent optionals become empty
// fields, as real receivers send them without a fix.

#include <string>
#include <string_view>
#include <vector>

#include "cavemap/protocol/records.hpp"

namespace cavemap::protocol::nmea {

// How a receiver formats numbers; the defaults are a u-blox's (hhmmss.00, ddmm.mmmmm).
struct Style {
  int time_decimals = 2;      // u-blox 2 ("hhmmss.00"), SiRF 3 ("hhmmss.000")
  int minute_decimals = 5;    // of ddmm.mmmm: u-blox 5, SiRF 4
  int dop_decimals = 2;       // u-blox 2, SiRF 1
  int speed_decimals = 3;     // knots: u-blox 3, SiRF 2
  int altitude_decimals = 1;  // GGA altitude and geoid separation, metres
  int error_decimals = 1;     // GST errors, metres
};

// "$" + body + "*hh" + CR LF, with the checksum of body.
[[nodiscard]] std::string finish(std::string_view body);

[[nodiscard]] std::string encode_gga(const GnssFix& fix, const Style& style = {});
[[nodiscard]] std::string encode_rmc(const GnssFix& fix, const Style& style = {});
[[nodiscard]] std::string encode_gll(const GnssFix& fix, const Style& style = {});
[[nodiscard]] std::string encode_gsa(const GnssDop& dop, const Style& style = {});
// One GSV sentence; gsv_set() splits a satellite list into the numbered sentences.
[[nodiscard]] std::string encode_gsv(const GnssSatellites& gsv);
[[nodiscard]] std::vector<std::string> gsv_set(std::string_view talker,
                                               const std::vector<GnssSatellite>& in_view);
[[nodiscard]] std::string encode_vtg(const GnssVelocity& vtg, const Style& style = {});
[[nodiscard]] std::string encode_hdt(const GnssHeading& hdt);
[[nodiscard]] std::string encode_zda(const GnssDateTime& zda, const Style& style = {});
[[nodiscard]] std::string encode_gst(const GnssErrorStats& gst, const Style& style = {});
[[nodiscard]] std::string encode_pkcfr(const TetherOffset& offset);

}  // namespace cavemap::protocol::nmea
