#include "cavemap/sim/seanet_ping.hpp"

#include <numbers>

#include "cavemap/protocol/seanet/message.hpp"

namespace cavemap::sim {

namespace seanet = protocol::seanet;

protocol::SonarPing ping_for_step(const seanet::HeadCommand& c, const MotorStep& step,
                                  std::uint8_t head_type) {
  const bool adc8 = (c.hd_ctrl & seanet::hd_ctrl::kAdc8On) != 0;
  const int ch = (c.hd_ctrl & seanet::hd_ctrl::kChan2) != 0 ? 1 : 0;
  protocol::SonarPing p;
  p.head_type = head_type;
  p.head_status = adc8 ? seanet::head_status::kAdc8 : std::uint8_t{0};
  p.sweep_code = step.sweep_code;
  p.hd_ctrl = static_cast<std::uint16_t>((c.hd_ctrl & ~seanet::hd_ctrl::kScanRight) |
                                         (step.scan_right ? seanet::hd_ctrl::kScanRight : 0));
  p.range_scale = c.range_scale;
  p.tx_n = c.tx_n[ch];
  p.gain = c.igain[ch];
  p.slope = c.slope[ch];
  p.ad_span = c.ad_span;
  p.ad_low = c.ad_low;
  p.ad_interval = c.ad_interval;
  p.left_limit = c.left_limit;
  p.right_limit = c.right_limit;
  p.step = c.step;
  p.bearing = step.bearing;
  p.adc8 = adc8;
  return p;
}

SceneRequest scene_request(const seanet::HeadCommand& command, std::uint16_t bearing,
                           double bin_length_m, std::uint64_t ping_index) {
  SceneRequest r;
  r.bearing = bearing;
  r.angle_rad =
      (bearing - seanet::kBearingAhead) * (2.0 * std::numbers::pi / seanet::kBearingUnitsPerTurn);
  r.bins = command.nbins;
  r.bin_length_m = bin_length_m;
  r.ping_index = ping_index;
  return r;
}

}  // namespace cavemap::sim
