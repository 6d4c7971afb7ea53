#pragma once
// JSON Schemas of the log's decoded channels (MCAP schema encoding "jsonschema"), one per
// record "type" of protocol::to_json, so that Foxglove lists every field for plotting
// (depth_m, heading_deg, lat/lon, bearing_deg, ...) (docs/protocols/mcap.md, "Decoded records as
// JSON").
//
// Adding a record type: add its row in protocol/src/acqlog/record_schemas.cpp. A type without
// a row is still logged, under a permissive schema, and the unit test names it.

#include <string>
#include <string_view>
#include <vector>

namespace cavemap::protocol::acqlog {

// "cavemap.head_data" for "head_data".
[[nodiscard]] std::string record_schema_name(std::string_view record_type);
// The schema text; a generic object schema for a type without a row.
[[nodiscard]] std::string record_json_schema(std::string_view record_type);
[[nodiscard]] bool has_record_schema(std::string_view record_type);
[[nodiscard]] std::vector<std::string> record_schema_types();

// The schema of /cavemap/events messages.
[[nodiscard]] std::string event_json_schema();

}  // namespace cavemap::protocol::acqlog
