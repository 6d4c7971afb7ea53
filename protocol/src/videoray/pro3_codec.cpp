// Pro III reply and control packet layouts (docs/protocols/videoray.md, "Pro III").

#include <cmath>

#include <fmt/format.h>

#include "cavemap/protocol/videoray/pro3.hpp"

namespace cavemap::protocol::videoray::pro3 {
namespace {

bool is_reply(Bytes f) {
  return f.size() == kReplySize && f[0] == kReplyLeader && f[1] == kModelPro3 &&
         f[2] == kReplyDataType && read_u16le(f, 3) <= kMaxRawHeading &&
         read_u16le(f, 5) <= kMaxRawDepth;
}

bool is_control(Bytes f) {
  return f.size() == kControlSize && f[0] == kControlLeader && f[1] == kModelPro3 &&
         f[2] <= kMaxThrusterCurrent && f[3] <= kMaxThrusterCurrent &&
         f[4] <= kMaxThrusterCurrent && f[5] <= kMaxLights;
}

}  // namespace

std::optional<FrameKind> classify_frame(Bytes frame) {
  if (is_reply(frame)) return FrameKind::reply;
  if (is_control(frame)) return FrameKind::control;
  return std::nullopt;
}

tl::expected<Reply, DecodeError> parse_reply(Bytes f) {
  if (f.size() != kReplySize) {
    return tl::unexpected(
        DecodeError{fmt::format("Pro III reply: {} bytes, expected {}", f.size(), kReplySize)});
  }
  if (f[0] != kReplyLeader || f[1] != kModelPro3 || f[2] != kReplyDataType) {
    return tl::unexpected(
        DecodeError{fmt::format("Pro III reply: leader {} is not 28 31 02", hex_dump(f.first(3)))});
  }
  Reply r{read_u16le(f, 3), read_u16le(f, 5)};
  if (r.raw_heading > kMaxRawHeading) {
    return tl::unexpected(DecodeError{
        fmt::format("Pro III reply: heading {} is beyond {}", r.raw_heading, kMaxRawHeading)});
  }
  if (r.raw_depth > kMaxRawDepth) {
    return tl::unexpected(DecodeError{
        fmt::format("Pro III reply: depth count {} is beyond {}", r.raw_depth, kMaxRawDepth)});
  }
  return r;
}

tl::expected<ControlPacket, DecodeError> parse_control(Bytes f) {
  if (f.size() != kControlSize) {
    return tl::unexpected(DecodeError{
        fmt::format("Pro III control packet: {} bytes, expected {}", f.size(), kControlSize)});
  }
  if (f[0] != kControlLeader || f[1] != kModelPro3) {
    return tl::unexpected(DecodeError{
        fmt::format("Pro III control packet: leader {} is not 23 31", hex_dump(f.first(2)))});
  }
  ControlPacket c{f[2], f[3], f[4], f[5], read_u16le(f, 6)};
  for (const std::uint8_t current : {c.port, c.starboard, c.vertical}) {
    if (current > kMaxThrusterCurrent) {
      return tl::unexpected(
          DecodeError{fmt::format("Pro III control packet: thruster current {} is beyond {}",
                                  current, kMaxThrusterCurrent)});
    }
  }
  if (c.lights > kMaxLights) {
    return tl::unexpected(DecodeError{
        fmt::format("Pro III control packet: lights {} is beyond {}", c.lights, kMaxLights)});
  }
  return c;
}

ByteVector encode_reply(const Reply& r) {
  ByteVector out{kReplyLeader, kModelPro3, kReplyDataType};
  put_u16le(out, r.raw_heading);
  put_u16le(out, r.raw_depth);
  return out;
}

double corrected_heading_deg(int raw, const Pro3Options& o) {
  const double r = static_cast<double>(raw);
  return wrap_360(o.heading_mirror ? o.heading_offset_deg - r : r + o.heading_offset_deg);
}

int raw_heading_for(double heading_deg, const Pro3Options& o) {
  const double raw =
      o.heading_mirror ? o.heading_offset_deg - heading_deg : heading_deg - o.heading_offset_deg;
  const auto r = static_cast<int>(std::lround(wrap_360(raw)));
  return r > kMaxRawHeading ? 0 : r;  // 359.6 rounds to 360, which is 0
}

double depth_m_from_raw(int raw, const Pro3Options& o) {
  const double gauge = (static_cast<double>(raw) - o.depth_zero_count) * o.depth_mbar_per_count;
  return depth_from_gauge_mbar(gauge, o.water_density);
}

int raw_depth_for(double depth_m, const Pro3Options& o) {
  const double count =
      gauge_mbar_from_depth(depth_m, o.water_density) / o.depth_mbar_per_count + o.depth_zero_count;
  const auto r = static_cast<long>(std::lround(count));
  return static_cast<int>(r < 0 ? 0 : r > kMaxRawDepth ? kMaxRawDepth : r);
}

}  // namespace cavemap::protocol::videoray::pro3
