#pragma once
// The "raw" driver: records a device's bytes in the acquisition log and decodes nothing.
// For a device cavemap has no driver for yet, and as the simplest possible driver.

#include <memory>

#include "cavemap/drivers/device_config.hpp"

namespace cavemap::drivers {

// Every chunk read is one frame: the session sees traffic (state, silence) without a format.
[[nodiscard]] std::unique_ptr<protocol::Framer> make_chunk_framer();
// Emits no records.
[[nodiscard]] std::unique_ptr<protocol::FrameDecoder> make_null_decoder();

DriverFactory configure_raw_driver(protocol::ConfigNode& node);
// Its keys and their defaults (docs/config.md, driver `raw`).
[[nodiscard]] protocol::KeyDefaults raw_driver_keys();

}  // namespace cavemap::drivers
