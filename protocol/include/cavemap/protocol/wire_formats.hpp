#pragma once
// The registry of wire formats that `cavemap decode --driver NAME` (and the log reader, and the
// fuzzers) can decode without a device. Adding a format: implement a Framer and a FrameDecoder,
// then add one entry in protocol/src/wire_formats.cpp.

#include <memory>
#include <span>
#include <string_view>

#include <tl/expected.hpp>

#include "cavemap/protocol/common/config_reader.hpp"
#include "cavemap/protocol/common/stream_decoder.hpp"

namespace cavemap::protocol {

struct WireFormat {
  std::string_view name;         // "seanet", "videoray-pro3", "nmea", ...
  std::string_view description;  // one line, for --help
  // Decoder options use the same keys as the device's config section; unknown keys fail.
  std::unique_ptr<StreamDecoder> (*make)(ConfigNode& options);
};

[[nodiscard]] std::span<const WireFormat> wire_formats();
[[nodiscard]] const WireFormat* find_wire_format(std::string_view name);

}  // namespace cavemap::protocol
