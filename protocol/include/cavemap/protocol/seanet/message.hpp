#pragma once
// Tritech SeaNet protocol constants: message types, node numbers, packet geometry and the bit
// fields of HdCtrl, HeadInf and head status. Section numbers refer to docs/protocols/seanet.md.

#include <cstddef>
#include <cstdint>
#include <string_view>

#include "cavemap/protocol/common/enum_names.hpp"

namespace cavemap::protocol::seanet {

// §2. Only the types cavemap sends or decodes are named; others are carried as numbers.
enum class MessageType : std::uint8_t {
  version_data = 1,
  head_data = 2,
  alive = 4,
  bbuser_data = 6,
  aux_data = 8,
  reboot = 16,
  head_command = 19,
  send_version = 23,
  send_bbuser = 24,
  send_data = 25,
  fpga_version_data = 57,  // DST only, after BBUser; layout not public
  fpga_cal_data = 63,      // DST only, after BBUser; layout not public
  stop_alives = 66,
};

// "mtHeadData", "mtAlive", ... or "type 42" for the rest (for error messages and logs).
[[nodiscard]] std::string_view message_name(std::uint8_t type);

// §1 node numbers: the host (surface) is 255, an imaging sonar 2.
inline constexpr std::uint8_t kHostNode = 0xFF;
inline constexpr std::uint8_t kSonarNode = 0x02;

// §1 framing geometry.
inline constexpr std::uint8_t kStartByte = '@';
inline constexpr std::uint8_t kEndByte = 0x0A;        // LF
inline constexpr std::size_t kHeaderBytes = 13;       // '@' .. node byte; the payload starts here
inline constexpr std::size_t kMinPacketBytes = 14;    // header + LF, no payload
inline constexpr std::size_t kLengthOverhead = 6;     // packet length = binary length + 6
inline constexpr std::size_t kMinBinaryLength = 8;    // 14-byte packet
inline constexpr std::size_t kMaxPacketBytes = 4096;  // §1 "Bound the buffer": 4 KiB (ROCK)
inline constexpr std::uint8_t kSequenceLast = 0x80;   // §1: hosts and every real reply send 0x80

// Packet offsets (§1).
inline constexpr std::size_t kOffHexLength = 1;
inline constexpr std::size_t kOffBinLength = 5;
inline constexpr std::size_t kOffTxNode = 7;
inline constexpr std::size_t kOffRxNode = 8;
inline constexpr std::size_t kOffCount = 9;
inline constexpr std::size_t kOffType = 10;
inline constexpr std::size_t kOffSequence = 11;
inline constexpr std::size_t kOffNode = 12;

// Fixed packet lengths of the host commands and the fixed-size replies (§2).
inline constexpr std::size_t kNoPayloadCommandBytes = 14;  // reboot, send version/BBUser, stop
inline constexpr std::size_t kSendDataBytes = 18;
inline constexpr std::size_t kHeadCommandBytes = 66;         // V3B 0x01
inline constexpr std::size_t kHeadCommandV3BBytes = 82;      // V3B 0x1D
inline constexpr std::size_t kGainCommandBytes = 31;         // V3B 0x1E
inline constexpr std::size_t kScanReverseCommandBytes = 15;  // V3B 0x0F
inline constexpr std::size_t kAliveBytes = 22;
inline constexpr std::size_t kVersionBytes = 25;
inline constexpr std::size_t kBBUserShortBytes = 175;
inline constexpr std::size_t kBBUserLongBytes = 264;
// §2 mtBBUserData facts: the byte that tells a DST (value 0x0F) and the full-duplex byte.
inline constexpr std::size_t kBBUserDstByte = 19;
inline constexpr std::size_t kBBUserDuplexByte = 146;
// §8: 4-bit values 0..15 scaled x17 put 15 at 255, one scale with 8-bit data.
inline constexpr std::uint8_t kNibbleScale = 17;

// §4 the "V3B params" byte that selects the mtHeadCommand form.
namespace v3b {
inline constexpr std::uint8_t kNormal = 0x01;         // 66 bytes, single channel
inline constexpr std::uint8_t kWithGainBlock = 0x1D;  // 82 bytes, adds the 16-byte V3B block
inline constexpr std::uint8_t kGainOnly = 0x1E;       // 31 bytes
inline constexpr std::uint8_t kScanReverse = 0x0F;    // 15 bytes
}  // namespace v3b

// §4 HdCtrl bits.
namespace hd_ctrl {
inline constexpr std::uint16_t kAdc8On = 0x0001;     // 1 = 8-bit bins, 0 = 4-bit packed
inline constexpr std::uint16_t kCont = 0x0002;       // 1 = continuous, 0 = sector
inline constexpr std::uint16_t kScanRight = 0x0004;  // direction; toggles at sector turns (§9)
inline constexpr std::uint16_t kInvert = 0x0008;
inline constexpr std::uint16_t kMotOff = 0x0010;
inline constexpr std::uint16_t kTxOff = 0x0020;
inline constexpr std::uint16_t kSpare = 0x0040;
inline constexpr std::uint16_t kChan2 = 0x0080;
inline constexpr std::uint16_t kRaw = 0x0100;     // always 1
inline constexpr std::uint16_t kHasMot = 0x0200;  // 1 for a sonar
inline constexpr std::uint16_t kApplyOffset = 0x0400;
inline constexpr std::uint16_t kPingPong = 0x0800;   // 0 for a scanning sonar
inline constexpr std::uint16_t kStareLLim = 0x1000;  // don't scan; point at LeftLim
inline constexpr std::uint16_t kReplyAsl = 0x2000;   // always 1 for a sonar
inline constexpr std::uint16_t kReplyThr = 0x4000;
inline constexpr std::uint16_t kIgnoreSensor = 0x8000;
// §15.4 / §9: the only bits worth comparing between the commanded and the reported HdCtrl.
inline constexpr std::uint16_t kComparable = kCont | kAdc8On | kInvert;
}  // namespace hd_ctrl

// §5 head status bits (mtHeadData byte 16).
namespace head_status {
inline constexpr std::uint8_t kHdPwrLoss = 0x01;  // the head is in reset
inline constexpr std::uint8_t kMotErr = 0x02;     // the motor lost sync: send parameters again
inline constexpr std::uint8_t kPrfSyncErr = 0x04;
inline constexpr std::uint8_t kPrfPingErr = 0x08;
inline constexpr std::uint8_t kAdc8 = 0x10;      // 8-bit data
inline constexpr std::uint8_t kAppended = 0x80;  // a message follows the bin data
}  // namespace head_status

// §5 sweep codes.
namespace sweep_code {
inline constexpr std::uint8_t kNormal = 0;
inline constexpr std::uint8_t kLeftLimit = 1;
inline constexpr std::uint8_t kRightLimit = 2;
inline constexpr std::uint8_t kCentre = 5;
}  // namespace sweep_code

// §5 head types seen in mtHeadData and sent in mtHeadCommand (§16).
inline constexpr std::uint8_t kHeadTypeDst = 0x11;
inline constexpr std::uint8_t kHeadTypeImaging = 0x02;

// §6 bearings: 1/16 gradian, 6400 per revolution; 3200 = ahead on an upright head.
inline constexpr int kBearingUnitsPerTurn = 6400;
inline constexpr int kBearingAhead = 3200;
inline constexpr double kDegreesPerBearingUnit = 360.0 / kBearingUnitsPerTurn;  // 0.05625

// §7 ADInterval unit and the usual speed of sound (§16).
inline constexpr double kAdIntervalSeconds = 640e-9;
inline constexpr double kDefaultSpeedOfSound = 1500.0;

// §4 bin-count limits: 800 on older heads, 1500 on a DST.
inline constexpr int kMaxBinsImaging = 800;
inline constexpr int kMaxBinsDst = 1500;
inline constexpr int kMinAdInterval = 5;  // §4 "practical minimum about 5" (ENSTA, Player)

// §8 4-bit data: the nibble order is disputed, so it is a setting.
enum class NibbleOrder : std::uint8_t {
  high_first,  // ENSTA, McGill, pySonar (cavemap's default, §16)
  low_first,   // ROCK
};
inline constexpr EnumNames<NibbleOrder, 2> kNibbleOrderNames{
    {{{NibbleOrder::high_first, "high_first"}, {NibbleOrder::low_first, "low_first"}}}};

}  // namespace cavemap::protocol::seanet
