#pragma once
// The mtHeadData a simulated SeaNet head sends for one motor step under its head command: the
// fields the command set (the selected channel's TxN, gain and slope, the ADC settings, range
// scale, sector and step), the step's bearing and sweep code, and the scan direction in HdCtrl's
// scanright (docs/protocols/seanet.md, "mtHeadData"). The simulated head, the golden captures and
// the decode benchmark all build their pings here, so a field the head reports is set once.

#include <cstdint>

#include "cavemap/protocol/records/sonar.hpp"
#include "cavemap/protocol/seanet/commands.hpp"
#include "cavemap/sim/seanet_motor.hpp"
#include "cavemap/sim/sonar_scene.hpp"

namespace cavemap::sim {

// The ping without its intensities (those are the scene's: render them from scene_request()).
// `head_type`: seanet::kHeadTypeDst or kHeadTypeImaging.
[[nodiscard]] protocol::SonarPing ping_for_step(const protocol::seanet::HeadCommand& command,
                                                const MotorStep& step, std::uint8_t head_type);

// What to ask the scene for that ping: the bearing (and its angle), the command's bins of
// `bin_length_m`, the ping's index. The time is left 0 (set it for a moving world).
[[nodiscard]] SceneRequest scene_request(const protocol::seanet::HeadCommand& command,
                                         std::uint16_t bearing, double bin_length_m,
                                         std::uint64_t ping_index);

}  // namespace cavemap::sim
