#pragma once
// The decoder's settings read from configuration. The keys are those of the device's config
// section (devices.sonar), so `cavemap decode --options` and cavemapd.json agree:
//
//   "nibble_order": "high_first" | "low_first"   4-bit data (docs/protocols/seanet.md §8), default
//   high_first "speed_of_sound_mps": 1500                     for bin_length_m (§7), 1300..1700
//   "mounting": { "orientation": "horizontal" | "vertical_athwartships" | "vertical_fore_aft",
//                 "inverted": false, "offset_forward_m": 0, "offset_starboard_m": 0,
//                 "offset_down_m": 0, "bearing_offset_deg": 0 }

#include "cavemap/protocol/common/config_reader.hpp"
#include "cavemap/protocol/seanet/decoder.hpp"

namespace cavemap::protocol::seanet {

// Reads the keys above from `node` (marking them used); throws ConfigError naming the key.
[[nodiscard]] DecoderOptions read_decoder_options(ConfigNode& node);
// Reads the `mounting` object (its own keys are checked: an unknown one is an error).
[[nodiscard]] SonarMounting read_mounting(ConfigNode& mounting_node);

}  // namespace cavemap::protocol::seanet
