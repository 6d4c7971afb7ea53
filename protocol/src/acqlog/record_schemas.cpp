#include "cavemap/protocol/acqlog/record_schemas.hpp"

#include <array>

#include <nlohmann/json.hpp>

#include "cavemap/protocol/acqlog/channel_layout.hpp"

namespace cavemap::protocol::acqlog {
namespace {

using nlohmann::json;

// One row per record type of record_json.cpp. Fields are "name:kind" with kind i (integer),
// n (number), b (boolean), s (string), o (object), ai (array of integers), an (array of
// numbers), ao (array of objects). Optional fields simply do not appear in a message (to_json
// leaves absent values out), so no field is "required" except "type".
struct Row {
  std::string_view type;
  std::string_view title;
  std::string_view fields;
};

constexpr std::array kRows = {
    Row{"alive", "SeaNet mtAlive (head state, about once a second)",
        "head_time_ms:i motor_position:i head_inf:i in_centre:b centred:b motoring:b "
        "motor_on:b dir:b in_scan:b no_params:b sent_cfg:b"},
    Row{"version", "SeaNet mtVersionData",
        "software_version:i info_bits:i serial_number:i program_length:i checksum:i node:i"},
    Row{"bbuser", "SeaNet mtBBUserData", "is_dst:b full_duplex:b payload_bytes:i"},
    Row{"aux", "SeaNet mtAuxData (bytes from the aux port)", "size:i text:s"},
    Row{"sonar_other", "Other SeaNet message, kept undecoded", "message_type:i payload_bytes:i"},
    Row{"head_data", "SeaNet mtHeadData: one sonar ping",
        "bearing:i bearing_deg:n bearing_rad:n head_angle_rad:n nbins:i bin_length_m:n "
        "range_m:n adc8:b head_type:i head_status:i sweep_code:i hd_ctrl:i gain:i slope:i "
        "ad_span:i ad_low:i ad_interval:i left_limit:i right_limit:i step:i mounting:o "
        "intensities:ai"},
    Row{"telemetry", "ROV telemetry (VideoRay)",
        "source:s heading_deg:n true_heading_deg:n declination_deg:n depth_m:n pitch_deg:n "
        "roll_deg:n "
        "water_temp_c:n raw_heading:i raw_depth:i"},
    Row{"fix", "GNSS position fix (GGA, RMC, GLL, gpsd TPV)",
        "sentence:s talker:s valid:b time:s date:s lat:n lon:n quality:i sats:i hdop:n "
        "alt_msl:n geoid_sep:n speed_mps:n course_deg:n magvar_deg:n mode:s"},
    Row{"heading", "True heading (HDT, gpsd ATT)", "talker:s true_deg:n"},
    Row{"satellites", "Satellites in view (one GSV sentence)",
        "talker:s total:i number:i in_view:i satellites:ao"},
    Row{"dop", "DOP and active satellites (GSA)",
        "talker:s selection:s fix_type:i prns:ai pdop:n hdop:n vdop:n"},
    Row{"velocity", "Course and speed over ground (VTG)",
        "talker:s course_deg:n course_mag_deg:n speed_mps:n mode:s"},
    Row{"datetime", "UTC date and time (ZDA)",
        "talker:s time:s date:s zone_hours:i zone_minutes:i"},
    Row{"error_stats", "Position error statistics (GST)",
        "talker:s time:s rms:n semi_major_m:n semi_minor_m:n orientation_deg:n sd_lat_m:n "
        "sd_lon_m:n sd_alt_m:n"},
    Row{"tether_offset", "Smart Tether offset of the ROV ($PKCFR)",
        "valid:b frame:s time:s dn:n de:n dd:n"},
    Row{"device_event", "Device state change", "device:s state:s message:s"},
};

json kind_schema(std::string_view kind) {
  if (kind == "i") return {{"type", "integer"}};
  if (kind == "n") return {{"type", "number"}};
  if (kind == "b") return {{"type", "boolean"}};
  if (kind == "s") return {{"type", "string"}};
  if (kind == "ai") return {{"type", "array"}, {"items", {{"type", "integer"}}}};
  if (kind == "an") return {{"type", "array"}, {"items", {{"type", "number"}}}};
  if (kind == "o") return {{"type", "object"}};
  return {{"type", "array"}, {"items", {{"type", "object"}}}};  // "ao"
}

json object_schema(std::string_view name, std::string_view title, std::string_view type,
                   std::string_view fields) {
  json props = json::object();
  props["type"] = {{"type", "string"}, {"const", type}};
  std::size_t pos = 0;
  while (pos < fields.size()) {
    std::size_t end = fields.find(' ', pos);
    if (end == std::string_view::npos) end = fields.size();
    const std::string_view field = fields.substr(pos, end - pos);
    const std::size_t colon = field.find(':');
    props[std::string(field.substr(0, colon))] = kind_schema(field.substr(colon + 1));
    pos = end + 1;
  }
  return {{"$schema", "https://json-schema.org/draft/2020-12/schema"},
          {"$id", std::string(name)},
          {"title", std::string(title)},
          {"type", "object"},
          {"properties", std::move(props)},
          {"required", json::array({"type"})}};
}

const Row* find_row(std::string_view type) {
  for (const Row& r : kRows) {
    if (r.type == type) return &r;
  }
  return nullptr;
}

}  // namespace

std::string record_schema_name(std::string_view record_type) {
  return "cavemap." + std::string(record_type);
}

bool has_record_schema(std::string_view record_type) {
  return find_row(record_type) != nullptr;
}

std::vector<std::string> record_schema_types() {
  std::vector<std::string> out;
  for (const Row& r : kRows) out.emplace_back(r.type);
  return out;
}

std::string record_json_schema(std::string_view record_type) {
  const std::string name = record_schema_name(record_type);
  if (const Row* r = find_row(record_type)) {
    return object_schema(name, r->title, r->type, r->fields).dump();
  }
  // A record type nobody described yet: still logged, and still an object with a "type".
  return object_schema(name, "Decoded record (no schema row yet)", record_type, "").dump();
}

std::string event_json_schema() {
  json j = object_schema(kEventSchemaName, "cavemapd event", "",
                         "message:s device:s state:s file:s previous_file:s next_file:s "
                         "dropped_messages:i dropped_bytes:i free_bytes:i");
  // Not one record type: "device_event", "config", "log_start", "log_stop", "log_rotate",
  // "log_fault", "log_resumed", "log_low_space" (docs/acquisition-log.md).
  j["properties"]["type"] = {{"type", "string"}};
  j["properties"]["config"] = {{"type", "object"}, {"description", "cavemapd.json as parsed"}};
  return j.dump();
}

}  // namespace cavemap::protocol::acqlog
