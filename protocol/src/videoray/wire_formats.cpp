#include "cavemap/protocol/videoray/wire_formats.hpp"

#include "cavemap/protocol/videoray/pro3.hpp"
#include "cavemap/protocol/videoray/pro4.hpp"
#include "cavemap/protocol/videoray/pro4_decoder.hpp"

namespace cavemap::protocol::videoray {

std::unique_ptr<StreamDecoder> make_pro3_stream(ConfigNode& options) {
  return std::make_unique<StreamDecoder>(
      pro3::make_framer(), std::make_unique<pro3::Decoder>(read_pro3_options(options)));
}

std::unique_ptr<StreamDecoder> make_pro4_stream(ConfigNode& options) {
  return std::make_unique<StreamDecoder>(
      pro4::make_framer(), std::make_unique<pro4::Decoder>(read_pro4_options(options)));
}

}  // namespace cavemap::protocol::videoray
