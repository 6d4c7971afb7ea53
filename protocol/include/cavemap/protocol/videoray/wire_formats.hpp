#pragma once
// The VideoRay entries of the wire-format registry (`cavemap decode --driver videoray-pro3 |
// videoray-pro4`). Options are the decoder keys of devices.rov (options.hpp).

#include <memory>

#include "cavemap/protocol/common/config_reader.hpp"
#include "cavemap/protocol/common/stream_decoder.hpp"

namespace cavemap::protocol::videoray {

[[nodiscard]] std::unique_ptr<StreamDecoder> make_pro3_stream(ConfigNode& options);
[[nodiscard]] std::unique_ptr<StreamDecoder> make_pro4_stream(ConfigNode& options);

}  // namespace cavemap::protocol::videoray
