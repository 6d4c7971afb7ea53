#include "cavemap/protocol/seanet/options.hpp"

namespace cavemap::protocol::seanet {

SonarMounting read_mounting(ConfigNode& node) {
  SonarMounting m;
  m.orientation =
      node.get_enum("orientation", SonarOrientation::horizontal, kSonarOrientationNames);
  m.inverted = node.get_bool("inverted", false);
  // A small ROV: the head sits within a few metres of the body origin.
  m.offset_forward_m = node.get_double("offset_forward_m", 0.0, -10.0, 10.0);
  m.offset_starboard_m = node.get_double("offset_starboard_m", 0.0, -10.0, 10.0);
  m.offset_down_m = node.get_double("offset_down_m", 0.0, -10.0, 10.0);
  m.bearing_offset_deg = node.get_double("bearing_offset_deg", 0.0, -360.0, 360.0);
  node.finish();
  return m;
}

DecoderOptions read_decoder_options(ConfigNode& node) {
  DecoderOptions o;
  o.nibble_order = node.get_enum("nibble_order", NibbleOrder::high_first, kNibbleOrderNames);
  o.speed_of_sound_mps =
      node.get_double("speed_of_sound_mps", kDefaultSpeedOfSound, 1300.0, 1700.0);
  ConfigNode mounting = node.child("mounting");
  o.mounting = read_mounting(mounting);
  return o;
}

}  // namespace cavemap::protocol::seanet
