#include "cavemap/drivers/gps/hunting_nmea_listener.hpp"

#include "cavemap/protocol/nmea/decoder.hpp"
#include "cavemap/protocol/nmea/framer.hpp"

namespace cavemap::drivers::gps {

std::unique_ptr<protocol::Framer> HuntingNmeaListener::make_framer() {
  return hunter_.watch(protocol::nmea::make_framer());
}

std::unique_ptr<protocol::FrameDecoder> HuntingNmeaListener::make_decoder() {
  return protocol::nmea::make_decoder();
}

}  // namespace cavemap::drivers::gps
