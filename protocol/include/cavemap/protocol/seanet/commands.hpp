#pragma once
// Host -> head commands (docs/protocols/seanet.md §1 canned packets, §4 mtHeadCommand): encoders
// for every command cavemap may send, and the parser the simulated head and DeviceDriver::may_send
// use.
//
// Encoders produce exactly the bytes of docs/protocols/seanet.md (uppercase hex, Tx 0xFF, Rx 0x02,
// count = binary length - 5, sequence 0x80, node 0x02). The parser is strict on framing and on
// each command's length and lenient where real hosts are sloppy and heads tolerate it (§11):
// the count byte, the node bytes and HdType.

#include <array>
#include <cstdint>
#include <string>
#include <variant>

#include <tl/expected.hpp>

#include "cavemap/protocol/common/bytes.hpp"
#include "cavemap/protocol/seanet/message.hpp"

namespace cavemap::protocol::seanet {

// The parameter block of the 66- and 82-byte mtHeadCommand, field for field (§4 "Offsets").
struct HeadCommand {
  std::uint8_t v3b = v3b::kWithGainBlock;  // kNormal (66 B) or kWithGainBlock (82 B)
  std::uint16_t hd_ctrl = 0;
  std::uint8_t hd_type = kHeadTypeImaging;
  std::uint32_t tx_n[2] = {0, 0};  // F * 2^32 / 32 MHz
  std::uint32_t rx_n[2] = {0, 0};  // (F + 455 kHz) * 2^32 / 32 MHz
  std::uint16_t tx_pulse_length_us = 0;
  std::uint16_t range_scale = 0;  // low 14 bits: decimetres; bits 14-15 units (0 = metres)
  std::uint16_t left_limit = 0;   // 1/16 gradian
  std::uint16_t right_limit = 0;
  std::uint8_t ad_span = 0;  // 255 * dB / 80
  std::uint8_t ad_low = 0;
  std::uint8_t igain[2] = {0, 0};  // 0..210
  std::uint16_t slope[2] = {0, 0};
  std::uint8_t mo_time = 0;       // 10 us units
  std::uint8_t step = 0;          // 1/16 gradian per ping
  std::uint16_t ad_interval = 0;  // 640 ns units
  std::uint16_t nbins = 0;
  std::uint16_t max_ad_buf = 0;
  std::uint16_t lockout_us = 0;
  std::uint16_t minor_axis = 0;
  std::uint8_t major_axis = 0;
  std::uint8_t ctl2 = 0;
  std::uint16_t scan_z = 0;
  // The 16-byte V3B block of the 82-byte form (ROCK's order).
  struct V3BBlock {
    std::uint8_t ad_span[2] = {0, 0};
    std::uint8_t ad_low[2] = {0, 0};
    std::uint8_t igain[2] = {0, 0};
    std::uint8_t adc_set_point[2] = {0, 0};
    std::uint16_t adv_slope[2] = {0, 0};
    std::uint16_t adv_slope_delay[2] = {0, 0};
    friend bool operator==(const V3BBlock&, const V3BBlock&) = default;
  } v3b_block;

  friend bool operator==(const HeadCommand&, const HeadCommand&) = default;
};

// The reduced gain-only form (V3B 0x1E, 31 bytes, ENSTA SetHeadCommandGainBSeanet).
struct GainCommand {
  std::uint8_t ad_span[2] = {0, 0};
  std::uint8_t ad_low[2] = {0, 0};
  std::uint8_t igain[2] = {0, 0};
  std::uint8_t spare[2] = {0, 0};
  std::uint16_t slope[2] = {0, 0};
  std::uint16_t slope_delay[2] = {0, 0};
  friend bool operator==(const GainCommand&, const GainCommand&) = default;
};

struct ScanReverseCommand {
  friend bool operator==(const ScanReverseCommand&, const ScanReverseCommand&) = default;
};
struct SendDataCommand {
  std::uint32_t time_ms = 0;  // informational only (§1)
  friend bool operator==(const SendDataCommand&, const SendDataCommand&) = default;
};
// mtReBoot, mtSendVersion, mtSendBBUser, mtStopAlives: no payload.
struct SimpleCommand {
  MessageType type = MessageType::reboot;
  friend bool operator==(const SimpleCommand&, const SimpleCommand&) = default;
};

using HostCommand =
    std::variant<SimpleCommand, SendDataCommand, HeadCommand, GainCommand, ScanReverseCommand>;

// Encoders.
[[nodiscard]] ByteVector encode_reboot();
[[nodiscard]] ByteVector encode_send_version();
[[nodiscard]] ByteVector encode_send_bbuser();
[[nodiscard]] ByteVector encode_stop_alives();
[[nodiscard]] ByteVector encode_send_data(std::uint32_t time_ms = 0);
// 66 bytes when command.v3b is kNormal, 82 bytes when kWithGainBlock (any other value is
// treated as kWithGainBlock).
[[nodiscard]] ByteVector encode_head_command(const HeadCommand& command);
[[nodiscard]] ByteVector encode_gain_command(const GainCommand& command);
[[nodiscard]] ByteVector encode_scan_reverse();
[[nodiscard]] ByteVector encode(const HostCommand& command);

// One whole packet -> the command it carries. Errors name the rule broken: framing, a type
// that is not a host command, a length that does not fit the type or V3B form.
[[nodiscard]] tl::expected<HostCommand, std::string> parse_host_command(Bytes packet);

// The safety rule (DeviceDriver::may_send): exactly one host command of a type in §2's
// host -> head table, byte for byte as cavemap's encoder writes it (uppercase hex, Tx 0xFF,
// Rx 0x02, count = binary length - 5, sequence 0x80, node 0x02).
[[nodiscard]] bool is_host_command(Bytes packet);

// §4 frequency words.
[[nodiscard]] std::uint32_t tx_n_for(double frequency_hz);
[[nodiscard]] std::uint32_t rx_n_for(double frequency_hz);
[[nodiscard]] double frequency_of_tx_n(std::uint32_t tx_n);

}  // namespace cavemap::protocol::seanet
