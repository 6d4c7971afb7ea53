#pragma once
// Synthetic records for the pose tests: what the GPS, tether, ROV and sonar drivers publish,
// with the receive time set (steady = t, UTC = t + a fixed epoch).

#include <cstdint>
#include <optional>

#include <GeographicLib/LocalCartesian.hpp>

#include "cavemap/mapping/pose/pose_config.hpp"
#include "cavemap/protocol/records.hpp"

namespace cavemap::test::pose {

inline constexpr std::int64_t kSecond = 1'000'000'000;
inline constexpr std::int64_t kMs = 1'000'000;
inline constexpr std::int64_t kUtcEpochNs = 1'700'000'000 * kSecond;

inline protocol::RxTime rx(std::int64_t t_ns) {
  return {t_ns, kUtcEpochNs + t_ns};
}

// A valid GGA-like fix: position, HDOP 1, geoid separation, UTC time of day from t.
inline protocol::GnssFix fix(std::int64_t t_ns, double lat, double lon, double geoid_sep = 20.0) {
  protocol::GnssFix f;
  f.time = rx(t_ns);
  f.sentence = "GGA";
  f.talker = "GP";
  f.utc = protocol::UtcTimeOfDay{t_ns / kMs};
  f.valid = true;
  f.lat_deg = lat;
  f.lon_deg = lon;
  f.quality = 1;
  f.satellites = 8;
  f.hdop = 1.0;
  f.alt_msl_m = 1.5;
  f.geoid_sep_m = geoid_sep;
  return f;
}

inline protocol::GnssFix no_fix(std::int64_t t_ns) {
  protocol::GnssFix f;
  f.time = rx(t_ns);
  f.sentence = "GGA";
  f.utc = protocol::UtcTimeOfDay{t_ns / kMs};
  f.valid = false;
  f.quality = 0;
  return f;
}

inline protocol::GnssHeading hdt(std::int64_t t_ns, double true_deg) {
  protocol::GnssHeading h;
  h.time = rx(t_ns);
  h.talker = "GP";
  h.true_deg = true_deg;
  return h;
}

inline protocol::TetherOffset offset(std::int64_t t_ns, double dn, double de, double dd,
                                     char frame = 'T', bool valid = true) {
  protocol::TetherOffset o;
  o.time = rx(t_ns);
  o.valid = valid;
  o.dn_m = dn;
  o.de_m = de;
  o.dd_m = dd;
  o.frame = frame;
  return o;
}

inline protocol::RovTelemetry rov(std::int64_t t_ns, std::optional<double> depth,
                                  std::optional<double> heading_true,
                                  std::optional<double> heading_mag = std::nullopt) {
  protocol::RovTelemetry r;
  r.time = rx(t_ns);
  r.source = "pro4";
  r.depth_m = depth;
  r.heading_true_deg = heading_true;
  r.heading_mag_deg = heading_mag;
  return r;
}

inline protocol::SonarPing ping(std::int64_t t_ns, std::uint16_t bearing,
                                protocol::SonarMounting mounting = {}) {
  protocol::SonarPing p;
  p.time = rx(t_ns);
  p.head_type = 0x11;
  p.bearing = bearing;
  p.bin_length_m = 0.0638;
  p.range_m = 50.0;
  p.intensities.assign(794, 17);
  p.mounting = mounting;
  return p;
}

// A lat/lon at (east, north) metres from a point, by GeographicLib itself.
struct Geo {
  double lat, lon;
};
inline Geo offset_geo(double lat0, double lon0, double h0, double east, double north) {
  GeographicLib::LocalCartesian enu(lat0, lon0, h0);
  double lat = 0, lon = 0, h = 0;
  enu.Reverse(east, north, 0.0, lat, lon, h);
  return {lat, lon};
}

}  // namespace cavemap::test::pose
