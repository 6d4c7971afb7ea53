#pragma once
// The NMEA and gpsd-JSON wire formats as StreamDecoders, for the wire-format registry
// (`cavemap decode --driver nmea|gpsd-json`), the fuzzers and the drivers.

#include <memory>

#include "cavemap/protocol/common/config_reader.hpp"
#include "cavemap/protocol/common/stream_decoder.hpp"

namespace cavemap::protocol::nmea {

// No options: GPS, Smart Tether and VideoRay Cockpit sentences all decode.
[[nodiscard]] std::unique_ptr<StreamDecoder> make_stream(ConfigNode& options);

}  // namespace cavemap::protocol::nmea

namespace cavemap::protocol::gpsd {

// Option "gpsd_device" (the gpsd driver's key): take TPV/ATT from that gpsd device only.
[[nodiscard]] std::unique_ptr<StreamDecoder> make_stream(ConfigNode& options);

}  // namespace cavemap::protocol::gpsd
