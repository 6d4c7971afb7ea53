#include "cavemap/protocol/nmea/stream.hpp"

#include "cavemap/protocol/nmea/decoder.hpp"
#include "cavemap/protocol/nmea/framer.hpp"
#include "cavemap/protocol/nmea/gpsd_json.hpp"

namespace cavemap::protocol::nmea {

std::unique_ptr<StreamDecoder> make_stream(ConfigNode&) {
  return std::make_unique<StreamDecoder>(make_framer(), make_decoder());
}

}  // namespace cavemap::protocol::nmea

namespace cavemap::protocol::gpsd {

std::unique_ptr<StreamDecoder> make_stream(ConfigNode& options) {
  DecoderOptions o;
  o.device = options.get_string("gpsd_device", o.device);
  return std::make_unique<StreamDecoder>(make_framer(), make_decoder(std::move(o)));
}

}  // namespace cavemap::protocol::gpsd
