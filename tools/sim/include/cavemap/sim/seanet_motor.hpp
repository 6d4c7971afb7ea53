#pragma once
// The transducer's motor of a simulated SeaNet head: where the next ping points, with the two
// sector-turn behaviours seen on real heads (docs/protocols/seanet.md §9).
//
//   dst          Micron DST 2017: clamp to the limit, report sweep code 1 (left) or 2 (right),
//                flip scanright in that reply, then step back along the previous grid
//                (... 1838, 1806, 1778*, 1806, 1838 ... with LeftLim 1778, step 32).
//   repeat_2005  SeaKing-type 2005: sweep code always 0, bearings on the grid the scan started
//                from; the turn bearing is emitted twice with the direction toggled; the right
//                turn stops at the last grid point inside RightLim, the left goes one point past
//                LeftLim (3904, 3968, 3968, 3904 and 2432, 2368, 2368, 2432).
//
// Continuous scans step round the circle in the scanright direction; stare mode (stareLLim)
// points at LeftLim.

#include <cstdint>

#include "cavemap/protocol/seanet/commands.hpp"

namespace cavemap::sim {

enum class SectorTurn : std::uint8_t { dst, repeat_2005 };

struct MotorStep {
  std::uint16_t bearing = 0;
  std::uint8_t sweep_code = 0;
  bool scan_right = true;  // direction after this ping (reported in HdCtrl scanright)
};

class SeanetMotor {
 public:
  explicit SeanetMotor(SectorTurn turn = SectorTurn::dst) : turn_(turn) {}

  // New parameters; the motor is at `position` now.
  void configure(const protocol::seanet::HeadCommand& command, std::uint16_t position);
  // mtHeadCommand V3B 0x0F.
  void reverse() { right_ = !right_; }
  // Where the next ping points.
  MotorStep next();

  [[nodiscard]] std::uint16_t position() const { return position_; }
  [[nodiscard]] bool scan_right() const { return right_; }
  void set_turn(SectorTurn turn) { turn_ = turn; }

 private:
  // Signed offset of a bearing from LeftLim, in (-3200, 3200].
  [[nodiscard]] int from_left(int bearing) const;
  [[nodiscard]] static std::uint16_t wrap(int bearing);
  MotorStep step_dst();
  MotorStep step_2005();

  SectorTurn turn_;
  bool continuous_ = true;
  bool stare_ = false;
  bool right_ = true;
  int left_ = 0;
  int width_ = 0;  // RightLim - LeftLim, going right, 1..6399
  int step_ = 16;
  std::uint16_t position_ = 3200;
  int grid_ = 0;  // dst: the last on-grid offset from LeftLim
  bool after_clamp_ = false;
  bool started_ = false;
};

}  // namespace cavemap::sim
