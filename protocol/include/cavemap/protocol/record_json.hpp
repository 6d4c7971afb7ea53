#pragma once
// Records as JSON objects: the one rendering used by `cavemap decode`, the acquisition log's
// decoded channels and the API, so that all three agree (docs/architecture.md, "The `cavemap`
// command-line contract").

#include <nlohmann/json_fwd.hpp>

#include "cavemap/protocol/records.hpp"

namespace cavemap::protocol {

// Always has "type" (e.g. "head_data", "fix", "telemetry"); absent optionals are left out.
// The receive time is not included: callers that want it add "t" themselves.
[[nodiscard]] nlohmann::json to_json(const Record& record);

// The "type" string of a record, without building the object.
[[nodiscard]] const char* record_type_name(const Record& record);

}  // namespace cavemap::protocol
