#pragma once
// The fan model's parameters from JSON: `map.beam.fan` of cavemapd.json (docs/config.md), read
// the same way by the daemon and `cavemap map`. Every key is optional; a missing one keeps the
// default of FanParams / EchoDetectorParams.

#include "cavemap/mapping/fan_model.hpp"
#include "cavemap/protocol/common/config_keys.hpp"
#include "cavemap/protocol/common/config_reader.hpp"

namespace cavemap::mapping {

// Reads `node` (map.beam.fan) and its `detection` section, and finishes both. Throws
// protocol::ConfigError naming the key ("map.beam.fan.return_p: 2 is out of range ...").
[[nodiscard]] FanParams parse_fan_params(protocol::ConfigNode& node);
// map.beam.fan's keys and defaults ("detection.min_threshold").
[[nodiscard]] protocol::KeyDefaults fan_defaults();

}  // namespace cavemap::mapping
