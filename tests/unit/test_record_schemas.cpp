// Every record type has a JSON schema, and what protocol::to_json writes fits it: a field the
// schema does not list, or lists with another type, would not plot in Foxglove.

#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "cavemap/protocol/acqlog/record_schemas.hpp"
#include "cavemap/protocol/record_json.hpp"

using namespace cavemap::protocol;
using nlohmann::json;

namespace {

template <std::size_t... I>
std::vector<Record> every_alternative(std::index_sequence<I...>) {
  return {Record(std::in_place_index<I>)...};
}

// Records with every optional present, so every field is checked.
std::vector<Record> full_records() {
  std::vector<Record> out =
      every_alternative(std::make_index_sequence<std::variant_size_v<Record>>{});
  GnssFix fix;
  fix.sentence = "GGA";
  fix.utc = UtcTimeOfDay{1000};
  fix.date = UtcDate{2024, 1, 2};
  fix.lat_deg = -37.5;
  fix.lon_deg = 175.25;
  fix.quality = 1;
  fix.satellites = 8;
  fix.hdop = 1.1;
  fix.alt_msl_m = 59.9;
  fix.geoid_sep_m = 1.0;
  fix.speed_mps = 0.5;
  fix.course_deg = 10.0;
  fix.magvar_deg = 19.5;
  fix.mode = 'A';
  out.emplace_back(fix);
  RovTelemetry t;
  t.heading_mag_deg = 1.0;
  t.heading_true_deg = 2.0;
  t.depth_m = 3.0;
  t.pitch_deg = 4.0;
  t.roll_deg = 5.0;
  t.water_temp_c = 6.0;
  t.raw_heading = 7;
  t.raw_depth = 8;
  out.emplace_back(t);
  GnssSatellites sats;
  sats.satellites.push_back({3, 40, 120, 33});
  out.emplace_back(sats);
  GnssDop dop;
  dop.prns = {1, 2};
  dop.pdop = dop.hdop = dop.vdop = 1.5;
  out.emplace_back(dop);
  GnssVelocity v;
  v.course_true_deg = v.course_mag_deg = v.speed_mps = 1.0;
  v.mode = 'D';
  out.emplace_back(v);
  GnssDateTime dt;
  dt.utc = UtcTimeOfDay{5};
  dt.date = UtcDate{2024, 5, 6};
  dt.zone_hours = dt.zone_minutes = 0;
  out.emplace_back(dt);
  GnssErrorStats e;
  e.utc = UtcTimeOfDay{5};
  e.rms = e.semi_major_m = e.semi_minor_m = e.orientation_deg = 1.0;
  e.sd_lat_m = e.sd_lon_m = e.sd_alt_m = 2.0;
  out.emplace_back(e);
  TetherOffset to;
  to.valid = true;
  to.utc = UtcTimeOfDay{5};
  out.emplace_back(to);
  SonarPing p;
  p.intensities = {1, 2, 3};
  out.emplace_back(p);
  SonarAux aux;
  aux.data = {'h', 'i'};
  out.emplace_back(aux);
  return out;
}

bool fits(const json& value, const json& schema) {
  const std::string type = schema.at("type");
  if (type == "integer") return value.is_number_integer();
  if (type == "number") return value.is_number();
  if (type == "boolean") return value.is_boolean();
  if (type == "string") return value.is_string();
  if (type == "object") return value.is_object();
  if (type == "array") {
    if (!value.is_array()) return false;
    for (const json& item : value) {
      if (!fits(item, schema.at("items"))) return false;
    }
    return true;
  }
  return false;
}

}  // namespace

TEST(RecordSchemas, EveryRecordTypeHasOneAndEveryFieldFitsIt) {
  for (const Record& r : full_records()) {
    const std::string type = record_type_name(r);
    ASSERT_TRUE(acqlog::has_record_schema(type)) << "no schema row for record type " << type;
    const json schema = json::parse(acqlog::record_json_schema(type));
    EXPECT_EQ(schema["type"], "object");  // Foxglove needs an object root with properties
    EXPECT_EQ(schema["$id"], "cavemap." + type);
    const json& props = schema.at("properties");
    const json value = to_json(r);
    for (const auto& [key, v] : value.items()) {
      ASSERT_TRUE(props.contains(key)) << type << ": field " << key << " is not in the schema";
      EXPECT_TRUE(fits(v, props[key]))
          << type << "." << key << " = " << v.dump() << " does not fit " << props[key].dump();
    }
    EXPECT_EQ(props["type"]["const"], type);
  }
}

TEST(RecordSchemas, AnUnknownTypeGetsAPermissiveObjectSchema) {
  EXPECT_FALSE(acqlog::has_record_schema("sonar_future"));
  const json s = json::parse(acqlog::record_json_schema("sonar_future"));
  EXPECT_EQ(s["type"], "object");
  EXPECT_EQ(s["properties"]["type"]["const"], "sonar_future");
}

TEST(RecordSchemas, TheEventSchemaDescribesTheEventFields) {
  const json s = json::parse(acqlog::event_json_schema());
  EXPECT_EQ(s["$id"], "cavemap.event");
  for (const char* key : {"type", "message", "device", "state", "config", "dropped_messages"}) {
    EXPECT_TRUE(s["properties"].contains(key)) << key;
  }
}
