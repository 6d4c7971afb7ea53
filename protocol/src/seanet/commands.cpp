#include "cavemap/protocol/seanet/commands.hpp"

#include <algorithm>
#include <cmath>

#include <fmt/format.h>

#include "cavemap/protocol/seanet/packet.hpp"

namespace cavemap::protocol::seanet {
namespace {

// docs/protocols/seanet.md §4: TxN = F * 2^32 / 32 MHz; its vectors (0x02999999 = 325 kHz,
// 0x05666666 = 675 kHz, 0x063D70A3 = 780 kHz) are the truncated values.
constexpr double kFrequencyWordPerHz = 4294967296.0 / 32e6;
constexpr double kReceiverOffsetHz = 455e3;  // §4 RxN: the receiver's IF offset

ByteVector simple(MessageType type) {
  return build_packet(host_fields(static_cast<std::uint8_t>(type)), {});
}

ByteVector head_command_packet(const ByteVector& payload) {
  return build_packet(host_fields(static_cast<std::uint8_t>(MessageType::head_command)), payload);
}

tl::unexpected<std::string> wrong_length(std::string_view what, std::size_t got, std::size_t want) {
  return tl::unexpected(fmt::format("{} must be {} bytes, got {}", what, want, got));
}

}  // namespace

std::uint32_t tx_n_for(double frequency_hz) {
  return static_cast<std::uint32_t>(std::floor(frequency_hz * kFrequencyWordPerHz));
}
std::uint32_t rx_n_for(double frequency_hz) {
  return tx_n_for(frequency_hz + kReceiverOffsetHz);
}
double frequency_of_tx_n(std::uint32_t tx_n) {
  return static_cast<double>(tx_n) / kFrequencyWordPerHz;
}

ByteVector encode_reboot() {
  return simple(MessageType::reboot);
}
ByteVector encode_send_version() {
  return simple(MessageType::send_version);
}
ByteVector encode_send_bbuser() {
  return simple(MessageType::send_bbuser);
}
ByteVector encode_stop_alives() {
  return simple(MessageType::stop_alives);
}

ByteVector encode_send_data(std::uint32_t time_ms) {
  ByteVector payload;
  put_u32le(payload, time_ms);
  return build_packet(host_fields(static_cast<std::uint8_t>(MessageType::send_data)), payload);
}

ByteVector encode_head_command(const HeadCommand& c) {
  const bool block = c.v3b != v3b::kNormal;
  ByteVector p;
  p.reserve(kHeadCommandV3BBytes);
  p.push_back(block ? v3b::kWithGainBlock : v3b::kNormal);
  put_u16le(p, c.hd_ctrl);
  p.push_back(c.hd_type);
  put_u32le(p, c.tx_n[0]);
  put_u32le(p, c.tx_n[1]);
  put_u32le(p, c.rx_n[0]);
  put_u32le(p, c.rx_n[1]);
  put_u16le(p, c.tx_pulse_length_us);
  put_u16le(p, c.range_scale);
  put_u16le(p, c.left_limit);
  put_u16le(p, c.right_limit);
  p.push_back(c.ad_span);
  p.push_back(c.ad_low);
  p.push_back(c.igain[0]);
  p.push_back(c.igain[1]);
  put_u16le(p, c.slope[0]);
  put_u16le(p, c.slope[1]);
  p.push_back(c.mo_time);
  p.push_back(c.step);
  put_u16le(p, c.ad_interval);
  put_u16le(p, c.nbins);
  put_u16le(p, c.max_ad_buf);
  put_u16le(p, c.lockout_us);
  put_u16le(p, c.minor_axis);
  p.push_back(c.major_axis);
  p.push_back(c.ctl2);
  put_u16le(p, c.scan_z);
  if (block) {
    const auto& b = c.v3b_block;
    p.insert(p.end(), {b.ad_span[0], b.ad_span[1], b.ad_low[0], b.ad_low[1], b.igain[0], b.igain[1],
                       b.adc_set_point[0], b.adc_set_point[1]});
    put_u16le(p, b.adv_slope[0]);
    put_u16le(p, b.adv_slope[1]);
    put_u16le(p, b.adv_slope_delay[0]);
    put_u16le(p, b.adv_slope_delay[1]);
  }
  return head_command_packet(p);
}

ByteVector encode_gain_command(const GainCommand& g) {
  ByteVector p{v3b::kGainOnly, g.ad_span[0], g.ad_span[1], g.ad_low[0], g.ad_low[1],
               g.igain[0],     g.igain[1],   g.spare[0],   g.spare[1]};
  put_u16le(p, g.slope[0]);
  put_u16le(p, g.slope[1]);
  put_u16le(p, g.slope_delay[0]);
  put_u16le(p, g.slope_delay[1]);
  return head_command_packet(p);
}

ByteVector encode_scan_reverse() {
  return head_command_packet(ByteVector{v3b::kScanReverse});
}

ByteVector encode(const HostCommand& command) {
  struct Visitor {
    ByteVector operator()(const SimpleCommand& c) const { return simple(c.type); }
    ByteVector operator()(const SendDataCommand& c) const { return encode_send_data(c.time_ms); }
    ByteVector operator()(const HeadCommand& c) const { return encode_head_command(c); }
    ByteVector operator()(const GainCommand& c) const { return encode_gain_command(c); }
    ByteVector operator()(const ScanReverseCommand&) const { return encode_scan_reverse(); }
  };
  return std::visit(Visitor{}, command);
}

namespace {

HeadCommand parse_head_block(Bytes p, bool block) {
  HeadCommand c;
  c.v3b = p[13];
  c.hd_ctrl = read_u16le(p, 14);
  c.hd_type = p[16];
  c.tx_n[0] = read_u32le(p, 17);
  c.tx_n[1] = read_u32le(p, 21);
  c.rx_n[0] = read_u32le(p, 25);
  c.rx_n[1] = read_u32le(p, 29);
  c.tx_pulse_length_us = read_u16le(p, 33);
  c.range_scale = read_u16le(p, 35);
  c.left_limit = read_u16le(p, 37);
  c.right_limit = read_u16le(p, 39);
  c.ad_span = p[41];
  c.ad_low = p[42];
  c.igain[0] = p[43];
  c.igain[1] = p[44];
  c.slope[0] = read_u16le(p, 45);
  c.slope[1] = read_u16le(p, 47);
  c.mo_time = p[49];
  c.step = p[50];
  c.ad_interval = read_u16le(p, 51);
  c.nbins = read_u16le(p, 53);
  c.max_ad_buf = read_u16le(p, 55);
  c.lockout_us = read_u16le(p, 57);
  c.minor_axis = read_u16le(p, 59);
  c.major_axis = p[61];
  c.ctl2 = p[62];
  c.scan_z = read_u16le(p, 63);
  if (block) {
    auto& b = c.v3b_block;
    b.ad_span[0] = p[65];
    b.ad_span[1] = p[66];
    b.ad_low[0] = p[67];
    b.ad_low[1] = p[68];
    b.igain[0] = p[69];
    b.igain[1] = p[70];
    b.adc_set_point[0] = p[71];
    b.adc_set_point[1] = p[72];
    b.adv_slope[0] = read_u16le(p, 73);
    b.adv_slope[1] = read_u16le(p, 75);
    b.adv_slope_delay[0] = read_u16le(p, 77);
    b.adv_slope_delay[1] = read_u16le(p, 79);
  }
  return c;
}

GainCommand parse_gain(Bytes p) {
  GainCommand g;
  g.ad_span[0] = p[14];
  g.ad_span[1] = p[15];
  g.ad_low[0] = p[16];
  g.ad_low[1] = p[17];
  g.igain[0] = p[18];
  g.igain[1] = p[19];
  g.spare[0] = p[20];
  g.spare[1] = p[21];
  g.slope[0] = read_u16le(p, 22);
  g.slope[1] = read_u16le(p, 24);
  g.slope_delay[0] = read_u16le(p, 26);
  g.slope_delay[1] = read_u16le(p, 28);
  return g;
}

tl::expected<HostCommand, std::string> parse_head_command(Bytes p) {
  if (p.size() < kScanReverseCommandBytes) {
    return tl::unexpected(fmt::format("mtHeadCommand of {} bytes has no V3B byte", p.size()));
  }
  switch (p[13]) {
    case v3b::kNormal:
      if (p.size() != kHeadCommandBytes) {
        return wrong_length("mtHeadCommand V3B 0x01", p.size(), kHeadCommandBytes);
      }
      return parse_head_block(p, false);
    case v3b::kWithGainBlock:
      if (p.size() != kHeadCommandV3BBytes) {
        return wrong_length("mtHeadCommand V3B 0x1D", p.size(), kHeadCommandV3BBytes);
      }
      return parse_head_block(p, true);
    case v3b::kGainOnly:
      if (p.size() != kGainCommandBytes) {
        return wrong_length("mtHeadCommand V3B 0x1E", p.size(), kGainCommandBytes);
      }
      return parse_gain(p);
    case v3b::kScanReverse:
      if (p.size() != kScanReverseCommandBytes) {
        return wrong_length("mtHeadCommand V3B 0x0F", p.size(), kScanReverseCommandBytes);
      }
      return ScanReverseCommand{};
    default:
      return tl::unexpected(
          fmt::format("mtHeadCommand V3B byte 0x{:02X} is not 0x01, 0x1D, "
                      "0x1E or 0x0F",
                      p[13]));
  }
}

}  // namespace

tl::expected<HostCommand, std::string> parse_host_command(Bytes packet) {
  auto header = check_framing(packet);
  if (!header) return tl::unexpected(header.error());
  const auto type = static_cast<MessageType>(header->type);
  switch (type) {
    case MessageType::reboot:
    case MessageType::send_version:
    case MessageType::send_bbuser:
    case MessageType::stop_alives:
      if (packet.size() != kNoPayloadCommandBytes) {
        return wrong_length(message_name(header->type), packet.size(), kNoPayloadCommandBytes);
      }
      return SimpleCommand{type};
    case MessageType::send_data:
      if (packet.size() != kSendDataBytes) {
        return wrong_length("mtSendData", packet.size(), kSendDataBytes);
      }
      return SendDataCommand{read_u32le(packet, 13)};
    case MessageType::head_command:
      return parse_head_command(packet);
    default:
      return tl::unexpected(fmt::format("type {} ({}) is not a host command", header->type,
                                        message_name(header->type)));
  }
}

bool is_host_command(Bytes packet) {
  // Exactly the bytes cavemap's encoder makes for the command it carries: uppercase hex, the
  // host's nodes, the right count and sequence, one packet.
  auto parsed = parse_host_command(packet);
  if (!parsed) return false;
  const ByteVector canonical = encode(*parsed);
  return std::equal(canonical.begin(), canonical.end(), packet.begin(), packet.end());
}

}  // namespace cavemap::protocol::seanet
