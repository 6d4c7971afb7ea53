// Section numbers (§) are those of docs/protocols/seanet.md.
#include "cavemap/protocol/seanet/decoder.hpp"

#include <fmt/format.h>

#include "cavemap/protocol/seanet/head_params.hpp"
#include "cavemap/protocol/seanet/packet.hpp"

namespace cavemap::protocol::seanet {
namespace {

// §5 mtHeadData offsets (imaging layout).
constexpr std::size_t kHdTotal = 13;
constexpr std::size_t kHdHeadType = 15;
constexpr std::size_t kHdStatus = 16;
constexpr std::size_t kHdSweep = 17;
constexpr std::size_t kHdCtrl = 18;
constexpr std::size_t kHdRangeScale = 20;
constexpr std::size_t kHdTxN = 22;
constexpr std::size_t kHdGain = 26;
constexpr std::size_t kHdSlope = 27;
constexpr std::size_t kHdAdSpan = 29;
constexpr std::size_t kHdAdLow = 30;
constexpr std::size_t kHdHeadingOffset = 31;
constexpr std::size_t kHdAdInterval = 33;
constexpr std::size_t kHdLeftLim = 35;
constexpr std::size_t kHdRightLim = 37;
constexpr std::size_t kHdStep = 39;
constexpr std::size_t kHdBearing = 40;
constexpr std::size_t kHdDbytes = 42;
constexpr std::size_t kHdBins = 44;  // §5 / §15.7: the first bin is at 44 (PeRL's 45 is a slip)
constexpr std::size_t kHdMinBytes = kHdBins + 1;
constexpr std::uint8_t kBBUserDstValue = 0x0F;
// §2 mtAuxData.
constexpr std::size_t kAuxSize = 13;
constexpr std::size_t kAuxData = 15;
tl::unexpected<DecodeError> error(std::string message) {
  return tl::unexpected(DecodeError{std::move(message)});
}

tl::unexpected<DecodeError> wrong_payload_length(std::string_view name, std::size_t got,
                                                 std::size_t want) {
  return error(fmt::format("{} must be {} bytes, got {}", name, want, got));
}

bool is_host_command_type(std::uint8_t type) {
  switch (static_cast<MessageType>(type)) {
    case MessageType::reboot:
    case MessageType::head_command:
    case MessageType::send_version:
    case MessageType::send_bbuser:
    case MessageType::send_data:
    case MessageType::stop_alives:
      return true;
    default:
      return false;
  }
}

}  // namespace

tl::expected<SonarAlive, DecodeError> decode_alive(Bytes p) {
  if (p.size() != kAliveBytes) return wrong_payload_length("mtAlive", p.size(), kAliveBytes);
  SonarAlive a;
  a.will_send = p[13];
  a.head_time_ms = read_u32le(p, 14);
  a.motor_position = read_u16le(p, 18);
  a.head_inf = p[20];
  return a;
}

tl::expected<SonarVersion, DecodeError> decode_version(Bytes p) {
  if (p.size() != kVersionBytes)
    return wrong_payload_length("mtVersionData", p.size(), kVersionBytes);
  SonarVersion v;
  v.software_version = p[13];
  v.info_bits = p[14];
  v.serial_number = read_u16le(p, 15);
  v.program_length = read_u32le(p, 17);
  v.checksum = read_u16le(p, 21);
  v.node = p[23];
  return v;
}

tl::expected<SonarBBUser, DecodeError> decode_bbuser(Bytes p) {
  // §2/§11: the block is undocumented and its length varies; keep it whole, whatever its size.
  SonarBBUser b;
  b.is_dst = p.size() > kBBUserDstByte && p[kBBUserDstByte] == kBBUserDstValue;
  b.full_duplex = p.size() > kBBUserDuplexByte + 1 && p[kBBUserDuplexByte] == 0;
  const Bytes payload = payload_of(p);
  b.payload.assign(payload.begin(), payload.end());
  return b;
}

tl::expected<SonarAux, DecodeError> decode_aux(Bytes p) {
  if (p.size() < kAuxData + 1) {
    return error(fmt::format("mtAuxData of {} bytes has no size field", p.size()));
  }
  const std::size_t size = read_u16le(p, kAuxSize);
  if (p.size() != kAuxData + size + 1) {
    return error(fmt::format("mtAuxData size {} does not fit a {}-byte packet (want {})", size,
                             p.size(), kAuxData + size + 1));
  }
  SonarAux a;
  a.data.assign(p.begin() + kAuxData, p.begin() + static_cast<std::ptrdiff_t>(kAuxData + size));
  return a;
}

tl::expected<SonarPing, DecodeError> decode_head_data(Bytes p, const DecoderOptions& o) {
  if (p.size() < kHdMinBytes) {
    return error(fmt::format("mtHeadData of {} bytes is shorter than its {}-byte header", p.size(),
                             kHdMinBytes));
  }
  const std::size_t total = read_u16le(p, kHdTotal);
  if (total + kMinPacketBytes != p.size()) {
    return error(
        fmt::format("mtHeadData total byte count {} does not fit a {}-byte packet "
                    "(want {})",
                    total, p.size(), p.size() - kMinPacketBytes));
  }
  SonarPing r;
  r.head_status = p[kHdStatus];
  const std::size_t dbytes = read_u16le(p, kHdDbytes);
  if (kHdMinBytes + dbytes > p.size()) {
    return error(
        fmt::format("mtHeadData Dbytes {} does not fit a {}-byte packet", dbytes, p.size()));
  }
  if (kHdMinBytes + dbytes < p.size() && (r.head_status & head_status::kAppended) == 0) {
    return error(
        fmt::format("mtHeadData has {} bytes after its {} data bytes but no appended-"
                    "message flag (head status 0x{:02X})",
                    p.size() - kHdMinBytes - dbytes, dbytes, r.head_status));
  }
  r.bearing = read_u16le(p, kHdBearing);
  if (r.bearing >= kBearingUnitsPerTurn) {
    return error(
        fmt::format("mtHeadData bearing {} is outside 0..{}", r.bearing, kBearingUnitsPerTurn - 1));
  }
  r.head_type = p[kHdHeadType];
  r.sweep_code = p[kHdSweep];
  r.hd_ctrl = read_u16le(p, kHdCtrl);
  r.range_scale = read_u16le(p, kHdRangeScale);
  r.tx_n = read_u32le(p, kHdTxN);
  r.gain = p[kHdGain];
  r.slope = read_u16le(p, kHdSlope);
  r.ad_span = p[kHdAdSpan];
  r.ad_low = p[kHdAdLow];
  r.heading_offset = read_u16le(p, kHdHeadingOffset);
  r.ad_interval = read_u16le(p, kHdAdInterval);
  r.left_limit = read_u16le(p, kHdLeftLim);
  r.right_limit = read_u16le(p, kHdRightLim);
  r.step = p[kHdStep];
  r.adc8 = (r.hd_ctrl & hd_ctrl::kAdc8On) != 0;
  r.range_m = range_m_of(r.range_scale);
  r.bin_length_m = bin_length_for(r.ad_interval, o.speed_of_sound_mps);
  r.mounting = o.mounting;
  const std::uint8_t* bins = p.data() + kHdBins;
  if (r.adc8) {
    r.intensities.assign(bins, bins + dbytes);
  } else {
    r.intensities.resize(2 * dbytes);
    const bool high_first = o.nibble_order == NibbleOrder::high_first;
    for (std::size_t i = 0; i < dbytes; ++i) {
      const auto high = static_cast<std::uint8_t>((bins[i] >> 4) * kNibbleScale);
      const auto low = static_cast<std::uint8_t>((bins[i] & 0x0F) * kNibbleScale);
      r.intensities[2 * i] = high_first ? high : low;
      r.intensities[2 * i + 1] = high_first ? low : high;
    }
  }
  return r;
}

DecodeResult Decoder::decode(const Frame& frame, RecordSink& out) {
  const Bytes p = frame.bytes;
  auto header = check_framing(p);
  if (!header) return error("SeaNet packet: " + header.error());
  const PacketHeader& h = *header;
  const auto type = static_cast<MessageType>(h.type);
  if (h.sequence != kSequenceLast) ++counters_.sequence_unexpected;
  const bool count_ok = h.count == expected_count(h.binary_length) ||
                        (type == MessageType::head_data && h.count == 0);
  if (!count_ok) ++counters_.count_byte_unexpected;

  auto emit = [&](auto&& decoded) -> DecodeResult {
    if (!decoded) return tl::unexpected(decoded.error());
    decoded->time = frame.time;
    out.on_record(std::move(*decoded));
    return {};
  };
  switch (type) {
    case MessageType::head_data: {
      auto ping = decode_head_data(p, options_);
      if (ping && ((ping->head_status & head_status::kAdc8) != 0) != ping->adc8) {
        ++counters_.adc8_status_mismatch;
      }
      return emit(std::move(ping));
    }
    case MessageType::alive:
      return emit(decode_alive(p));
    case MessageType::version_data:
      return emit(decode_version(p));
    case MessageType::bbuser_data:
      if (p.size() != kBBUserShortBytes && p.size() != kBBUserLongBytes) {
        ++counters_.bbuser_unusual_length;
      }
      return emit(decode_bbuser(p));
    case MessageType::aux_data:
      return emit(decode_aux(p));
    default: {
      if (is_host_command_type(h.type)) ++counters_.host_commands;
      SonarOther o;
      o.time = frame.time;
      o.message_type = h.type;
      const Bytes payload = payload_of(p);
      o.payload.assign(payload.begin(), payload.end());
      out.on_record(std::move(o));
      return {};
    }
  }
}

}  // namespace cavemap::protocol::seanet
