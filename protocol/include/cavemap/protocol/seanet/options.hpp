#pragma once
// The decoder's settings read from configuration. The keys are those of the device's config
// section (devices.sonar: nibble_order, speed_of_sound_mps and the mounting object), so `cavemap
// decode --options` and cavemapd.json agree; docs/config.md lists them with their defaults,
// which are DecoderOptions' and SonarMounting's.

#include "cavemap/protocol/common/config_keys.hpp"
#include "cavemap/protocol/common/config_reader.hpp"
#include "cavemap/protocol/seanet/decoder.hpp"

namespace cavemap::protocol::seanet {

// The decoder's own keys, `mounting` (a sub-object) apart.
[[nodiscard]] const ConfigKeys<DecoderOptions>& decoder_keys();
// The keys of the `mounting` object.
[[nodiscard]] const ConfigKeys<SonarMounting>& mounting_keys();

// Reads the keys above from `node` (marking them used); throws ConfigError naming the key.
[[nodiscard]] DecoderOptions read_decoder_options(ConfigNode& node);
// Reads the `mounting` object (its own keys are checked: an unknown one is an error).
[[nodiscard]] SonarMounting read_mounting(ConfigNode& mounting_node);

}  // namespace cavemap::protocol::seanet
