#pragma once
// Decoded Tritech SeaNet messages (docs/protocols/seanet.md). Field names follow that page.

#include <cmath>
#include <cstdint>
#include <numbers>
#include <string_view>
#include <vector>

#include "cavemap/protocol/common/enum_names.hpp"
#include "cavemap/protocol/common/rx_time.hpp"
#include "cavemap/protocol/seanet/message.hpp"

namespace cavemap::protocol {

// mtAlive (docs/protocols/seanet.md §2): sent about once a second, carries the HeadInf state bits.
struct SonarAlive {
  RxTime time;
  std::uint8_t will_send = 0;
  std::uint32_t head_time_ms = 0;
  std::uint16_t motor_position = 0;  // 1/16 gradian
  std::uint8_t head_inf = 0;

  static constexpr std::uint8_t kInCentre = 0x01;
  static constexpr std::uint8_t kCentred = 0x02;
  static constexpr std::uint8_t kMotoring = 0x04;
  static constexpr std::uint8_t kMotorOn = 0x08;
  static constexpr std::uint8_t kDir = 0x10;
  static constexpr std::uint8_t kInScan = 0x20;
  static constexpr std::uint8_t kNoParams = 0x40;
  static constexpr std::uint8_t kSentCfg = 0x80;
  [[nodiscard]] bool has(std::uint8_t bit) const { return (head_inf & bit) != 0; }
};

// mtVersionData.
struct SonarVersion {
  RxTime time;
  std::uint8_t software_version = 0;
  std::uint8_t info_bits = 0;
  std::uint16_t serial_number = 0;
  std::uint32_t program_length = 0;
  std::uint16_t checksum = 0;
  std::uint8_t node = 0;
};

// mtBBUserData: mostly undocumented; kept whole, with the two facts that are known.
struct SonarBBUser {
  RxTime time;
  bool is_dst = false;                // byte 19 == 0x0F
  bool full_duplex = false;           // !byte 146 (ROCK); false when the packet is too short
  std::vector<std::uint8_t> payload;  // packet bytes 13 .. end-2 (packet byte n = payload[n-13])
};

// mtAuxData: bytes from a device on the DST aux port (e.g. an echosounder's ASCII).
struct SonarAux {
  RxTime time;
  std::vector<std::uint8_t> data;
};

// Any other well-framed SeaNet message (FPGA version/calibration data, ...): kept, not decoded.
struct SonarOther {
  RxTime time;
  std::uint8_t message_type = 0;
  std::vector<std::uint8_t> payload;
};

// How the head sits on the ROV (config devices.sonar.mounting), stamped onto every ping so
// that the pose estimator and the log agree on one source of truth.
//
// The ROV body frame is X forward, Y starboard, Z down (the offsets below). The head's forward
// (bearing 3200) and the sense of increasing bearing map onto it as follows:
//   horizontal             the X-Y plane: forward = +X, positive angles turn to +Y (starboard)
//   vertical_athwartships  the Y-Z plane: forward = -Z (up), positive angles turn to +Y
//   vertical_fore_aft      the X-Z plane: forward = -Z (up), positive angles turn to +X
// `inverted` flips the sense; `bearing_offset_deg` turns the head about the scan-plane normal in
// the vehicle's frame. mapping/head_geometry.hpp is the one place that turns this into beams.
enum class SonarOrientation : std::uint8_t {
  horizontal,             // scans the horizontal plane; bearing 3200 = ROV forward
  vertical_athwartships,  // scans the vertical plane across the ROV (cross-sections)
  vertical_fore_aft,      // scans the vertical plane along the ROV's axis
};
// As the configuration and the records' JSON spell them.
inline constexpr EnumNames<SonarOrientation, 3> kSonarOrientationNames{
    {{{SonarOrientation::horizontal, "horizontal"},
      {SonarOrientation::vertical_athwartships, "vertical_athwartships"},
      {SonarOrientation::vertical_fore_aft, "vertical_fore_aft"}}}};
[[nodiscard]] constexpr std::string_view to_string(SonarOrientation o) {
  return kSonarOrientationNames.name(o);
}

struct SonarMounting {
  SonarOrientation orientation = SonarOrientation::horizontal;
  bool inverted = false;          // head mounted upside down: bearings run the other way
  double offset_forward_m = 0.0;  // head position in the ROV body frame
  double offset_starboard_m = 0.0;
  double offset_down_m = 0.0;
  double bearing_offset_deg = 0.0;  // added to every bearing (alignment calibration)

  friend bool operator==(const SonarMounting&, const SonarMounting&) = default;
};

// mtHeadData, imaging layout (docs/protocols/seanet.md §5), with intensities on one 0..255 scale.
struct SonarPing {
  RxTime time;
  std::uint8_t head_type = 0;
  std::uint8_t head_status = 0;
  std::uint8_t sweep_code = 0;
  std::uint16_t hd_ctrl = 0;
  std::uint16_t range_scale = 0;  // raw field; range_m is derived
  std::uint32_t tx_n = 0;
  std::uint8_t gain = 0;
  std::uint16_t slope = 0;
  std::uint8_t ad_span = 0;
  std::uint8_t ad_low = 0;
  std::uint16_t heading_offset = 0;
  std::uint16_t ad_interval = 0;  // 640 ns units
  std::uint16_t left_limit = 0;
  std::uint16_t right_limit = 0;
  std::uint8_t step = 0;
  std::uint16_t bearing = 0;  // 1/16 gradian, 0..6399; 3200 = ahead on an upright head
  bool adc8 = true;           // 8-bit data; false = 4-bit, scaled x17 to 0..255
  double range_m = 0.0;       // from RangeScale (informational)
  double bin_length_m = 0.0;  // from ADInterval and the speed of sound, what the head really did
  std::vector<std::uint8_t> intensities;
  SonarMounting mounting;

  static constexpr std::uint8_t kStatusHdPwrLoss = 0x01;
  static constexpr std::uint8_t kStatusMotErr = 0x02;

  // The raw bearing in radians, 0..2pi, on the same scale as `bearing` (0 = astern, §6).
  [[nodiscard]] double bearing_rad() const {
    return bearing * (2.0 * std::numbers::pi / seanet::kBearingUnitsPerTurn);
  }
  // The bearing as an angle in the head's own frame: radians from the head's forward (3200),
  // positive to the head's right (starboard on an upright head), in [-pi, pi).
  // docs/protocols/seanet.md §6 "degrees from ahead, clockwise" in radians.
  [[nodiscard]] double head_angle_rad() const {
    constexpr int kTurn = seanet::kBearingUnitsPerTurn;
    constexpr double kRadPerUnit = 2.0 * std::numbers::pi / kTurn;
    int rel = (static_cast<int>(bearing) - seanet::kBearingAhead) % kTurn;
    if (rel >= kTurn / 2) rel -= kTurn;
    if (rel < -kTurn / 2) rel += kTurn;
    return rel * kRadPerUnit;
  }
  // The head reported that its motor lost sync (§5): the bearing cannot be trusted.
  [[nodiscard]] bool motor_error() const { return (head_status & kStatusMotErr) != 0; }
};

}  // namespace cavemap::protocol
