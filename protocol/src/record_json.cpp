#include "cavemap/protocol/record_json.hpp"

#include <fmt/format.h>
#include <nlohmann/json.hpp>

namespace cavemap::protocol {
namespace {

using nlohmann::json;

template <class T>
void put(json& j, const char* key, const std::optional<T>& v) {
  if (v) j[key] = *v;
}

std::string format_time(const UtcTimeOfDay& t) {
  const std::int64_t ms = t.ms;
  return fmt::format("{:02}:{:02}:{:02}.{:03}", ms / 3'600'000, (ms / 60'000) % 60,
                     (ms / 1000) % 60, ms % 1000);
}
std::string format_date(const UtcDate& d) {
  return fmt::format("{:04}-{:02}-{:02}", d.year, d.month, d.day);
}
void put_time(json& j, const std::optional<UtcTimeOfDay>& t) {
  if (t) j["time"] = format_time(*t);
}
void put_date(json& j, const std::optional<UtcDate>& d) {
  if (d) j["date"] = format_date(*d);
}
std::string char_string(char c) {
  return std::string(1, c);
}

struct ToJson {
  json operator()(const SonarAlive& r) const {
    return {{"type", "alive"},
            {"head_time_ms", r.head_time_ms},
            {"motor_position", r.motor_position},
            {"head_inf", r.head_inf},
            {"in_centre", r.has(SonarAlive::kInCentre)},
            {"centred", r.has(SonarAlive::kCentred)},
            {"motoring", r.has(SonarAlive::kMotoring)},
            {"motor_on", r.has(SonarAlive::kMotorOn)},
            {"dir", r.has(SonarAlive::kDir)},
            {"in_scan", r.has(SonarAlive::kInScan)},
            {"no_params", r.has(SonarAlive::kNoParams)},
            {"sent_cfg", r.has(SonarAlive::kSentCfg)}};
  }
  json operator()(const SonarVersion& r) const {
    return {{"type", "version"},
            {"software_version", r.software_version},
            {"info_bits", r.info_bits},
            {"serial_number", r.serial_number},
            {"program_length", r.program_length},
            {"checksum", r.checksum},
            {"node", r.node}};
  }
  json operator()(const SonarBBUser& r) const {
    return {{"type", "bbuser"},
            {"is_dst", r.is_dst},
            {"full_duplex", r.full_duplex},
            {"payload_bytes", r.payload.size()}};
  }
  json operator()(const SonarAux& r) const {
    return {{"type", "aux"},
            {"size", r.data.size()},
            {"text", std::string(r.data.begin(), r.data.end())}};
  }
  json operator()(const SonarOther& r) const {
    return {{"type", "sonar_other"},
            {"message_type", r.message_type},
            {"payload_bytes", r.payload.size()}};
  }
  json operator()(const SonarPing& r) const {
    json j = {{"type", "head_data"},
              {"bearing", r.bearing},
              {"bearing_deg", r.bearing * 360.0 / seanet::kBearingUnitsPerTurn},
              {"bearing_rad", r.bearing_rad()},
              {"head_angle_rad", r.head_angle_rad()},
              {"nbins", r.intensities.size()},
              {"bin_length_m", r.bin_length_m},
              {"range_m", r.range_m},
              {"adc8", r.adc8},
              {"head_type", r.head_type},
              {"head_status", r.head_status},
              {"sweep_code", r.sweep_code},
              {"hd_ctrl", r.hd_ctrl},
              {"gain", r.gain},
              {"slope", r.slope},
              {"ad_span", r.ad_span},
              {"ad_low", r.ad_low},
              {"ad_interval", r.ad_interval},
              {"left_limit", r.left_limit},
              {"right_limit", r.right_limit},
              {"step", r.step},
              {"mounting",
               {{"orientation", to_string(r.mounting.orientation)},
                {"inverted", r.mounting.inverted},
                {"offset_forward_m", r.mounting.offset_forward_m},
                {"offset_starboard_m", r.mounting.offset_starboard_m},
                {"offset_down_m", r.mounting.offset_down_m},
                {"bearing_offset_deg", r.mounting.bearing_offset_deg}}},
              {"intensities", r.intensities}};
    return j;
  }
  json operator()(const RovTelemetry& r) const {
    json j = {{"type", "telemetry"}, {"source", r.source}};
    put(j, "heading_deg", r.heading_mag_deg);
    put(j, "true_heading_deg", r.heading_true_deg);
    put(j, "declination_deg", r.declination_deg);
    put(j, "depth_m", r.depth_m);
    put(j, "pitch_deg", r.pitch_deg);
    put(j, "roll_deg", r.roll_deg);
    put(j, "water_temp_c", r.water_temp_c);
    put(j, "raw_heading", r.raw_heading);
    put(j, "raw_depth", r.raw_depth);
    return j;
  }
  json operator()(const GnssFix& r) const {
    json j = {{"type", "fix"}, {"sentence", r.sentence}, {"talker", r.talker}, {"valid", r.valid}};
    put_time(j, r.utc);
    put_date(j, r.date);
    put(j, "lat", r.lat_deg);
    put(j, "lon", r.lon_deg);
    put(j, "quality", r.quality);
    put(j, "sats", r.satellites);
    put(j, "hdop", r.hdop);
    put(j, "alt_msl", r.alt_msl_m);
    put(j, "geoid_sep", r.geoid_sep_m);
    put(j, "speed_mps", r.speed_mps);
    put(j, "course_deg", r.course_deg);
    put(j, "magvar_deg", r.magvar_deg);
    if (r.mode) j["mode"] = char_string(*r.mode);
    return j;
  }
  json operator()(const GnssHeading& r) const {
    return {{"type", "heading"}, {"talker", r.talker}, {"true_deg", r.true_deg}};
  }
  json operator()(const GnssSatellites& r) const {
    json sats = json::array();
    for (const auto& s : r.satellites) {
      json o = {{"prn", s.prn}};
      put(o, "el", s.elevation_deg);
      put(o, "az", s.azimuth_deg);
      put(o, "snr", s.snr_db);
      sats.push_back(std::move(o));
    }
    return {{"type", "satellites"},        {"talker", r.talker},   {"total", r.total_sentences},
            {"number", r.sentence_number}, {"in_view", r.in_view}, {"satellites", std::move(sats)}};
  }
  json operator()(const GnssDop& r) const {
    json j = {{"type", "dop"},
              {"talker", r.talker},
              {"selection", char_string(r.selection)},
              {"fix_type", r.fix_type},
              {"prns", r.prns}};
    put(j, "pdop", r.pdop);
    put(j, "hdop", r.hdop);
    put(j, "vdop", r.vdop);
    return j;
  }
  json operator()(const GnssVelocity& r) const {
    json j = {{"type", "velocity"}, {"talker", r.talker}};
    put(j, "course_deg", r.course_true_deg);
    put(j, "course_mag_deg", r.course_mag_deg);
    put(j, "speed_mps", r.speed_mps);
    if (r.mode) j["mode"] = char_string(*r.mode);
    return j;
  }
  json operator()(const GnssDateTime& r) const {
    json j = {{"type", "datetime"}, {"talker", r.talker}};
    put_time(j, r.utc);
    put_date(j, r.date);
    put(j, "zone_hours", r.zone_hours);
    put(j, "zone_minutes", r.zone_minutes);
    return j;
  }
  json operator()(const GnssErrorStats& r) const {
    json j = {{"type", "error_stats"}, {"talker", r.talker}};
    put_time(j, r.utc);
    put(j, "rms", r.rms);
    put(j, "semi_major_m", r.semi_major_m);
    put(j, "semi_minor_m", r.semi_minor_m);
    put(j, "orientation_deg", r.orientation_deg);
    put(j, "sd_lat_m", r.sd_lat_m);
    put(j, "sd_lon_m", r.sd_lon_m);
    put(j, "sd_alt_m", r.sd_alt_m);
    return j;
  }
  json operator()(const TetherOffset& r) const {
    json j = {{"type", "tether_offset"}, {"valid", r.valid}, {"frame", char_string(r.frame)}};
    put_time(j, r.utc);
    if (r.valid) {
      j["dn"] = r.dn_m;
      j["de"] = r.de_m;
      j["dd"] = r.dd_m;
    }
    return j;
  }
  json operator()(const DeviceEvent& r) const {
    return {{"type", "device_event"},
            {"device", r.device},
            {"state", std::string(to_string(r.state))},
            {"message", r.message}};
  }
};

struct TypeName {
  const char* operator()(const SonarAlive&) const { return "alive"; }
  const char* operator()(const SonarVersion&) const { return "version"; }
  const char* operator()(const SonarBBUser&) const { return "bbuser"; }
  const char* operator()(const SonarAux&) const { return "aux"; }
  const char* operator()(const SonarOther&) const { return "sonar_other"; }
  const char* operator()(const SonarPing&) const { return "head_data"; }
  const char* operator()(const RovTelemetry&) const { return "telemetry"; }
  const char* operator()(const GnssFix&) const { return "fix"; }
  const char* operator()(const GnssHeading&) const { return "heading"; }
  const char* operator()(const GnssSatellites&) const { return "satellites"; }
  const char* operator()(const GnssDop&) const { return "dop"; }
  const char* operator()(const GnssVelocity&) const { return "velocity"; }
  const char* operator()(const GnssDateTime&) const { return "datetime"; }
  const char* operator()(const GnssErrorStats&) const { return "error_stats"; }
  const char* operator()(const TetherOffset&) const { return "tether_offset"; }
  const char* operator()(const DeviceEvent&) const { return "device_event"; }
};

}  // namespace

json to_json(const Record& record) {
  return std::visit(ToJson{}, record);
}

const char* record_type_name(const Record& record) {
  return std::visit(TypeName{}, record);
}

std::string_view to_string(DeviceState s) {
  return kDeviceStateNames.name(s);
}

}  // namespace cavemap::protocol
