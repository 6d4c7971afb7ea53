// Section numbers (§) are those of docs/protocols/seanet.md.
#include "cavemap/protocol/seanet/packet.hpp"

#include <algorithm>

#include <fmt/format.h>

namespace cavemap::protocol::seanet {
namespace {

int hex_value(std::uint8_t c) {
  if (c >= '0' && c <= '9') return c - '0';
  if (c >= 'A' && c <= 'F') return c - 'A' + 10;
  if (c >= 'a' && c <= 'f') return c - 'a' + 10;
  return -1;
}

constexpr char kUpperHex[] = "0123456789ABCDEF";

}  // namespace

std::string_view message_name(std::uint8_t type) {
  switch (static_cast<MessageType>(type)) {
    case MessageType::version_data:
      return "mtVersionData";
    case MessageType::head_data:
      return "mtHeadData";
    case MessageType::alive:
      return "mtAlive";
    case MessageType::bbuser_data:
      return "mtBBUserData";
    case MessageType::aux_data:
      return "mtAuxData";
    case MessageType::reboot:
      return "mtReBoot";
    case MessageType::head_command:
      return "mtHeadCommand";
    case MessageType::send_version:
      return "mtSendVersion";
    case MessageType::send_bbuser:
      return "mtSendBBUser";
    case MessageType::send_data:
      return "mtSendData";
    case MessageType::fpga_version_data:
      return "mtFpgaVersionData";
    case MessageType::fpga_cal_data:
      return "mtFpgaCalData";
    case MessageType::stop_alives:
      return "mtStopAlives";
  }
  return "unnamed type";
}

std::optional<std::uint16_t> parse_hex_length(const std::uint8_t* digits) {
  unsigned v = 0;
  for (int i = 0; i < 4; ++i) {
    const int d = hex_value(digits[i]);
    if (d < 0) return std::nullopt;
    v = (v << 4) | static_cast<unsigned>(d);
  }
  return static_cast<std::uint16_t>(v);
}

ByteVector build_packet(const PacketFields& f, Bytes payload) {
  const std::size_t max_payload = kMaxPacketBytes - kMinPacketBytes;
  if (payload.size() > max_payload) payload = payload.first(max_payload);
  const auto binary_length = static_cast<std::uint16_t>(payload.size() + kMinBinaryLength);
  ByteVector out;
  out.reserve(payload.size() + kMinPacketBytes);
  out.push_back(kStartByte);
  for (int shift = 12; shift >= 0; shift -= 4) {  // most significant digit first (§1)
    out.push_back(static_cast<std::uint8_t>(kUpperHex[(binary_length >> shift) & 0xF]));
  }
  put_u16le(out, binary_length);
  out.push_back(f.tx_node);
  out.push_back(f.rx_node);
  out.push_back(f.count.value_or(expected_count(binary_length)));
  out.push_back(f.type);
  out.push_back(f.sequence);
  out.push_back(f.node);
  out.insert(out.end(), payload.begin(), payload.end());
  out.push_back(kEndByte);
  return out;
}

PacketHeader read_header(Bytes p) {
  PacketHeader h;
  h.binary_length = read_u16le(p, kOffBinLength);
  h.tx_node = p[kOffTxNode];
  h.rx_node = p[kOffRxNode];
  h.count = p[kOffCount];
  h.type = p[kOffType];
  h.sequence = p[kOffSequence];
  h.node = p[kOffNode];
  return h;
}

tl::expected<PacketHeader, std::string> check_framing(Bytes p) {
  if (p.size() < kMinPacketBytes) {
    return tl::unexpected(fmt::format("{} bytes is shorter than the smallest packet ({})", p.size(),
                                      kMinPacketBytes));
  }
  if (p[0] != kStartByte) {
    return tl::unexpected(fmt::format("starts with 0x{:02X}, not '@'", p[0]));
  }
  const auto hex = parse_hex_length(&p[kOffHexLength]);
  if (!hex) {
    return tl::unexpected(fmt::format("length digits \"{}\" are not 4 hex digits",
                                      as_chars(p.subspan(kOffHexLength, 4))));
  }
  const std::uint16_t binary = read_u16le(p, kOffBinLength);
  if (*hex != binary) {
    return tl::unexpected(
        fmt::format("hex length 0x{:04X} differs from binary length 0x{:04X}", *hex, binary));
  }
  if (binary < kMinBinaryLength) {
    return tl::unexpected(
        fmt::format("binary length {} is below the minimum {}", binary, kMinBinaryLength));
  }
  const std::size_t total = binary + kLengthOverhead;
  if (total > kMaxPacketBytes) {
    return tl::unexpected(
        fmt::format("length {} exceeds the {}-byte bound", total, kMaxPacketBytes));
  }
  if (p.size() != total) {
    return tl::unexpected(
        fmt::format("length field says {} bytes, packet has {}", total, p.size()));
  }
  if (p[total - 1] != kEndByte) {
    return tl::unexpected(fmt::format("ends with 0x{:02X}, not LF", p[total - 1]));
  }
  return read_header(p);
}

}  // namespace cavemap::protocol::seanet
