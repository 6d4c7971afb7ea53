#pragma once
// One SeaNet packet (docs/protocols/seanet.md §1): '@', 4 ASCII-hex length digits, the same length
// as u16 LE, Tx node, Rx node, byte count, type, sequence, node, payload, LF.
//
// build_packet() is the one place that lays out a packet, used by every encoder (host commands,
// the simulated head's replies, the V4LOG rebuild). check_framing() is the framer's acceptance
// test, usable on its own (may_send, the simulated head's input).

#include <cstdint>
#include <optional>
#include <string>

#include <tl/expected.hpp>

#include "cavemap/protocol/common/bytes.hpp"
#include "cavemap/protocol/seanet/message.hpp"

namespace cavemap::protocol::seanet {

struct PacketHeader {
  std::uint16_t binary_length = 0;  // packet length - 6
  std::uint8_t tx_node = 0;
  std::uint8_t rx_node = 0;
  std::uint8_t count = 0;
  std::uint8_t type = 0;
  std::uint8_t sequence = 0;
  std::uint8_t node = 0;

  [[nodiscard]] std::size_t packet_length() const { return binary_length + kLengthOverhead; }
};

struct PacketFields {
  std::uint8_t type = 0;
  std::uint8_t tx_node = kHostNode;
  std::uint8_t rx_node = kSonarNode;
  std::uint8_t sequence = kSequenceLast;
  std::uint8_t node = kSonarNode;
  // The byte count (offset 9). Absent: payload + 3, the value every host command carries
  // (§1: count = binary length - 5). Real mtHeadData replies carry 0 here.
  std::optional<std::uint8_t> count;
};

// Fields of a host -> head packet of `type` (Tx 0xFF, Rx 0x02) and of a head -> host one.
[[nodiscard]] inline PacketFields host_fields(std::uint8_t type) {
  PacketFields f;
  f.type = type;
  return f;
}
[[nodiscard]] inline PacketFields head_fields(std::uint8_t type) {
  PacketFields f;
  f.type = type;
  f.tx_node = kSonarNode;
  f.rx_node = kHostNode;
  return f;
}

// The packet a payload makes. The payload must leave the packet within kMaxPacketBytes
// (callers build bounded payloads; a longer one is truncated to fit, never overflows).
[[nodiscard]] ByteVector build_packet(const PacketFields& fields, Bytes payload);

// The count byte a host sends for a packet with this binary length (§1: binary length - 5).
[[nodiscard]] constexpr std::uint8_t expected_count(std::size_t binary_length) {
  return static_cast<std::uint8_t>((binary_length - 5) & 0xFF);
}

// Strict framing check of exactly one whole packet (§11 "strict" rows): '@', four hex digits
// (either case), hex == binary length, binary length >= 8, packet <= kMaxPacketBytes, the
// bytes given are exactly binary length + 6, and the last is LF. The error names the check.
[[nodiscard]] tl::expected<PacketHeader, std::string> check_framing(Bytes packet);

// Header fields of a packet that passed check_framing (no checks).
[[nodiscard]] PacketHeader read_header(Bytes packet);

// The payload: bytes 13 .. length-2 (without the LF). The packet must have passed framing.
[[nodiscard]] inline Bytes payload_of(Bytes packet) {
  return packet.subspan(kHeaderBytes, packet.size() - kHeaderBytes - 1);
}

// Value of the 4 ASCII-hex digits at `digits` (either case), or nullopt if one is not hex.
[[nodiscard]] std::optional<std::uint16_t> parse_hex_length(const std::uint8_t* digits);

}  // namespace cavemap::protocol::seanet
