#include "cavemap/sim/seanet_motor.hpp"

#include "cavemap/protocol/seanet/message.hpp"

namespace cavemap::sim {
namespace {

namespace seanet = protocol::seanet;
constexpr int kTurn = seanet::kBearingUnitsPerTurn;

}  // namespace

std::uint16_t SeanetMotor::wrap(int b) {
  b %= kTurn;
  if (b < 0) b += kTurn;
  return static_cast<std::uint16_t>(b);
}

int SeanetMotor::from_left(int bearing) const {
  const int u = wrap(bearing - left_);
  // Outside the sector, a bearing counts as past whichever limit is nearer.
  return u <= width_ + (kTurn - width_) / 2 ? u : u - kTurn;
}

void SeanetMotor::configure(const seanet::HeadCommand& c, std::uint16_t position) {
  continuous_ = (c.hd_ctrl & seanet::hd_ctrl::kCont) != 0;
  stare_ = (c.hd_ctrl & seanet::hd_ctrl::kStareLLim) != 0;
  right_ = (c.hd_ctrl & seanet::hd_ctrl::kScanRight) != 0;
  left_ = wrap(c.left_limit);
  width_ = wrap(c.right_limit - c.left_limit);
  if (width_ == 0) continuous_ = true;  // no sector to sweep
  step_ = c.step == 0 ? 1 : c.step;
  position_ = wrap(position);
  started_ = false;
  after_clamp_ = false;
  if (!continuous_ && !stare_) {
    const int s = from_left(position_);
    if (s < 0 || s > width_) position_ = wrap(right_ ? left_ : left_ + width_);
    grid_ = from_left(position_);
  }
}

MotorStep SeanetMotor::next() {
  if (stare_) {
    position_ = static_cast<std::uint16_t>(left_);
    return {position_, seanet::sweep_code::kNormal, right_};
  }
  if (!started_) {  // the first ping is where the transducer already points
    started_ = true;
    return {position_, seanet::sweep_code::kNormal, right_};
  }
  if (continuous_) {
    position_ = wrap(position_ + (right_ ? step_ : -step_));
    return {position_, seanet::sweep_code::kNormal, right_};
  }
  return turn_ == SectorTurn::dst ? step_dst() : step_2005();
}

MotorStep SeanetMotor::step_dst() {
  if (after_clamp_) {
    // Back onto the grid the sweep came along.
    after_clamp_ = false;
    position_ = wrap(left_ + grid_);
    return {position_, seanet::sweep_code::kNormal, right_};
  }
  const int target = grid_ + (right_ ? step_ : -step_);
  if (right_ && target >= width_) {
    position_ = wrap(left_ + width_);
    right_ = false;
    if (target == width_) {
      grid_ = width_;
    } else {
      after_clamp_ = true;
    }
    return {position_, seanet::sweep_code::kRightLimit, right_};
  }
  if (!right_ && target <= 0) {
    position_ = wrap(left_);
    right_ = true;
    if (target == 0) {
      grid_ = 0;
    } else {
      after_clamp_ = true;
    }
    return {position_, seanet::sweep_code::kLeftLimit, right_};
  }
  grid_ = target;
  position_ = wrap(left_ + grid_);
  return {position_, seanet::sweep_code::kNormal, right_};
}

MotorStep SeanetMotor::step_2005() {
  if (right_) {
    const int next = position_ + step_;
    if (from_left(next) > width_) {  // the last grid point inside RightLim: emit it again
      right_ = false;
      return {position_, seanet::sweep_code::kNormal, right_};
    }
    position_ = wrap(next);
    return {position_, seanet::sweep_code::kNormal, right_};
  }
  if (from_left(position_) < 0) {  // one grid point past LeftLim: emit it again
    right_ = true;
    return {position_, seanet::sweep_code::kNormal, right_};
  }
  position_ = wrap(position_ - step_);
  return {position_, seanet::sweep_code::kNormal, right_};
}

}  // namespace cavemap::sim
