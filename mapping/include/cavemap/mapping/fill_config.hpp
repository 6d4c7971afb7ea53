#pragma once
// Wall-filling parameters from JSON: the `map.fill` section of cavemapd.json and the `params` of
// the API's `fill` request (docs/config.md, docs/api.md). Every key is optional; a missing one
// keeps the value already in `base` (the config's defaults, or the daemon's configured values
// for a request), so a request says only what it changes.
//
//   {"axis": "z", "threshold": 0.7, "cluster_radius_m": 0.15, "cutoff_angle_deg": 25,
//    "max_gap_m": 5, "min_cluster_cells": 1, "interpolation": "linear",
//    "confidence_length_m": 1, "direction": "cells" | [x, y, z], "segment_length_m": 12}

#include <string>
#include <string_view>

#include <nlohmann/json_fwd.hpp>
#include <tl/expected.hpp>

#include "cavemap/mapping/wall_fill.hpp"
#include "cavemap/protocol/common/config_keys.hpp"
#include "cavemap/protocol/common/config_reader.hpp"

namespace cavemap::mapping {

// Reads the keys above from `node` (not finish(): the caller may read keys of its own first).
// Throws protocol::ConfigError naming the key ("map.fill.threshold: 2 is out of range ...").
// "direction": "track" is accepted only when allow_track (cavemap fill --track).
[[nodiscard]] FillParams parse_fill_params(protocol::ConfigNode& node, const FillParams& base,
                                           bool allow_track = false);

// The same from a parsed value (the API request's "params"); keys are reported as "params.<key>".
// map.fill's keys (keep_files apart: it is the daemon's) and defaults.
[[nodiscard]] protocol::KeyDefaults fill_defaults();

[[nodiscard]] tl::expected<FillParams, std::string> parse_fill_params_value(
    const nlohmann::json& value, const FillParams& base = {});

// A JSON object of the keys above, every key checked and nothing else allowed: the API's
// `params`, and what the fuzz target drives. Errors are one line naming the key.
[[nodiscard]] tl::expected<FillParams, std::string> parse_fill_params_json(
    std::string_view text, const FillParams& base = {});

// The figures of a fill, as the API's FILL reply and `cavemap fill --json` print them.
[[nodiscard]] nlohmann::json to_json(const FillStats& s);
// The parameters, every key as parse_fill_params reads it.
[[nodiscard]] nlohmann::json to_json(const FillParams& p);

[[nodiscard]] std::string_view to_string(FillAxis a);
[[nodiscard]] std::string_view to_string(FillInterpolation i);
[[nodiscard]] std::string_view to_string(DirectionSource d);

}  // namespace cavemap::mapping
