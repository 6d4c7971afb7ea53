#pragma once
// What a map is (its parameters and its lineage) as the API's replies and the viewer's `map`
// message both carry it (docs/api.md, docs/viewer.md): one spelling for every reader.

#include <cstdint>
#include <string>

#include <nlohmann/json_fwd.hpp>

#include "cavemap/mapping/map_params.hpp"

namespace cavemap::mapping {

// Lineages travel as 16 hex digits: a JSON number loses bits above 2^53 in many clients.
[[nodiscard]] std::string lineage_string(std::uint64_t lineage);

// resolution_m, brick_side, log_odds_step, clamp_low, clamp_high, unknown, anchor (or null).
[[nodiscard]] nlohmann::json map_params_json(const MapParams& params);

}  // namespace cavemap::mapping
