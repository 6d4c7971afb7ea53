#include "cavemap/protocol/seanet/options.hpp"

namespace cavemap::protocol::seanet {

const ConfigKeys<SonarMounting>& mounting_keys() {
  using M = SonarMounting;
  // A small ROV: the head sits within a few metres of the body origin.
  static const ConfigKeys<M> keys = {
      key("orientation", &M::orientation, kSonarOrientationNames),
      key("inverted", &M::inverted),
      key("offset_forward_m", &M::offset_forward_m, -10.0, 10.0),
      key("offset_starboard_m", &M::offset_starboard_m, -10.0, 10.0),
      key("offset_down_m", &M::offset_down_m, -10.0, 10.0),
      key("bearing_offset_deg", &M::bearing_offset_deg, -360.0, 360.0),
  };
  return keys;
}

const ConfigKeys<DecoderOptions>& decoder_keys() {
  using O = DecoderOptions;
  static const ConfigKeys<O> keys = {
      key("nibble_order", &O::nibble_order, kNibbleOrderNames),
      key("speed_of_sound_mps", &O::speed_of_sound_mps, 1300.0, 1700.0),
  };
  return keys;
}

SonarMounting read_mounting(ConfigNode& node) {
  SonarMounting m;
  read_keys(node, mounting_keys(), m);
  node.finish();
  return m;
}

DecoderOptions read_decoder_options(ConfigNode& node) {
  DecoderOptions o;
  read_keys(node, decoder_keys(), o);
  ConfigNode mounting = node.child("mounting");
  o.mounting = read_mounting(mounting);
  return o;
}

}  // namespace cavemap::protocol::seanet
