// Section numbers (§) are those of docs/protocols/seanet.md.
#include "cavemap/protocol/seanet/replies.hpp"

#include <algorithm>

#include "cavemap/protocol/seanet/packet.hpp"

namespace cavemap::protocol::seanet {
namespace {

PacketFields reply_fields(MessageType type, ReplyNodes n) {
  PacketFields f;
  f.type = static_cast<std::uint8_t>(type);
  f.tx_node = n.head;
  f.rx_node = n.host;
  f.node = n.head;
  return f;
}

std::uint8_t to_nibble(std::uint8_t v) {
  return static_cast<std::uint8_t>((v + kNibbleScale / 2) / kNibbleScale);  // nearest, 0..15
}

}  // namespace

ByteVector encode_alive(const SonarAlive& a, ReplyNodes n) {
  ByteVector p{a.will_send};
  put_u32le(p, a.head_time_ms);
  put_u16le(p, a.motor_position);
  p.push_back(a.head_inf);
  return build_packet(reply_fields(MessageType::alive, n), p);
}

ByteVector encode_version(const SonarVersion& v, ReplyNodes n) {
  ByteVector p{v.software_version, v.info_bits};
  put_u16le(p, v.serial_number);
  put_u32le(p, v.program_length);
  put_u16le(p, v.checksum);
  p.push_back(v.node);
  return build_packet(reply_fields(MessageType::version_data, n), p);
}

ByteVector encode_bbuser(Bytes payload, ReplyNodes n) {
  return build_packet(reply_fields(MessageType::bbuser_data, n), payload);
}

ByteVector encode_aux(Bytes data, ReplyNodes n) {
  const std::size_t max = kMaxPacketBytes - kMinPacketBytes - 2;
  if (data.size() > max) data = data.first(max);
  ByteVector p;
  p.reserve(data.size() + 2);
  put_u16le(p, static_cast<std::uint16_t>(data.size()));
  p.insert(p.end(), data.begin(), data.end());
  return build_packet(reply_fields(MessageType::aux_data, n), p);
}

ByteVector encode_other(std::uint8_t type, Bytes payload, ReplyNodes n) {
  PacketFields f = reply_fields(MessageType::alive, n);
  f.type = type;
  return build_packet(f, payload);
}

ByteVector encode_head_data(const SonarPing& r, NibbleOrder order, Bytes appended, ReplyNodes n) {
  ByteVector bins;
  if (r.adc8) {
    bins.assign(r.intensities.begin(), r.intensities.end());
  } else {
    bins.resize((r.intensities.size() + 1) / 2);
    for (std::size_t i = 0; i < bins.size(); ++i) {
      const std::uint8_t first = to_nibble(r.intensities[2 * i]);
      const std::uint8_t second =
          2 * i + 1 < r.intensities.size() ? to_nibble(r.intensities[2 * i + 1]) : 0;
      bins[i] = order == NibbleOrder::high_first ? static_cast<std::uint8_t>((first << 4) | second)
                                                 : static_cast<std::uint8_t>((second << 4) | first);
    }
  }
  // Keep the packet within the framer's bound whatever the caller asks for.
  const std::size_t max_data = kMaxPacketBytes - 45;
  if (bins.size() > max_data) bins.resize(max_data);
  if (bins.size() + appended.size() > max_data) appended = appended.first(max_data - bins.size());

  const std::size_t packet_length = 45 + bins.size() + appended.size();
  ByteVector p;
  p.reserve(packet_length);
  put_u16le(p, static_cast<std::uint16_t>(packet_length - kMinPacketBytes));  // total (§5)
  p.push_back(r.head_type);
  p.push_back(appended.empty() ? r.head_status
                               : static_cast<std::uint8_t>(r.head_status | head_status::kAppended));
  p.push_back(r.sweep_code);
  put_u16le(p, r.hd_ctrl);
  put_u16le(p, r.range_scale);
  put_u32le(p, r.tx_n);
  p.push_back(r.gain);
  put_u16le(p, r.slope);
  p.push_back(r.ad_span);
  p.push_back(r.ad_low);
  put_u16le(p, r.heading_offset);
  put_u16le(p, r.ad_interval);
  put_u16le(p, r.left_limit);
  put_u16le(p, r.right_limit);
  p.push_back(r.step);
  put_u16le(p, r.bearing);
  put_u16le(p, static_cast<std::uint16_t>(bins.size()));
  p.insert(p.end(), bins.begin(), bins.end());
  p.insert(p.end(), appended.begin(), appended.end());
  PacketFields f = reply_fields(MessageType::head_data, n);
  f.count = 0;  // §1: every real head-data packet carries 0 here
  return build_packet(f, p);
}

ByteVector make_bbuser_payload(bool dst, bool full_duplex, bool long_form) {
  ByteVector p((long_form ? kBBUserLongBytes : kBBUserShortBytes) - kMinPacketBytes, 0);
  p[kBBUserDstByte - kHeaderBytes] = dst ? 0x0F : 0x00;
  p[kBBUserDuplexByte - kHeaderBytes] = full_duplex ? 0 : 1;
  return p;
}

}  // namespace cavemap::protocol::seanet
