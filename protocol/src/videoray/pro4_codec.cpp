// PRO4 packet layout, the read-request encoder and the reply encoder (docs/protocols/videoray.md,
// "Pro 4").

#include <algorithm>

#include <fmt/format.h>

#include "cavemap/protocol/videoray/pro4.hpp"

namespace cavemap::protocol::videoray::pro4 {
namespace {

constexpr std::uint8_t kLowestReadable = reg::kLastControl + 1;  // 0x0E

tl::unexpected<DecodeError> codec_error(std::string message) {
  return tl::unexpected(DecodeError{"PRO4: " + std::move(message)});
}

}  // namespace

std::uint8_t xor_of(Bytes bytes) {
  std::uint8_t x = 0;
  for (std::uint8_t b : bytes) x ^= b;
  return x;
}

tl::expected<Packet, DecodeError> parse_packet(Bytes f) {
  if (f.size() < kHeaderSize + 1) {
    return codec_error(fmt::format("{} bytes is shorter than a header and checksum", f.size()));
  }
  Packet p;
  if (f[0] == kRequestSync1 && f[1] == kRequestSync2) {
    p.header.response = false;
  } else if (f[0] == kResponseSync1 && f[1] == kResponseSync2) {
    p.header.response = true;
  } else {
    return codec_error(fmt::format("sync {} is neither FA AF nor FD DF", hex_dump(f.first(2))));
  }
  if (xor_of(f.first(kHeaderSize - 1)) != f[kHeaderSize - 1]) {
    return codec_error(fmt::format("header checksum {:02X}, expected {:02X}", f[kHeaderSize - 1],
                                   xor_of(f.first(kHeaderSize - 1))));
  }
  p.header.node = f[2];
  p.header.flags = f[3];
  p.header.address = f[4];
  std::size_t payload_start = kHeaderSize;
  p.header.length = f[5];
  if (f[5] == kLengthExtended) {
    payload_start += kExtendedLengthSize;
    if (f.size() < payload_start + 1) {
      return codec_error("extended length announced, but the packet ends in its length field");
    }
    if ((f[7] ^ f[8]) != f[9]) {
      return codec_error(
          fmt::format("extended length checksum {:02X}, expected {:02X}", f[9], f[7] ^ f[8]));
    }
    p.header.length = read_u16le(f, 7);
  }
  if (p.header.length > kMaxPayload) {
    return codec_error(
        fmt::format("payload length {} is beyond the bound of {}", p.header.length, kMaxPayload));
  }
  if (f.size() != payload_start + p.header.length + 1) {
    return codec_error(fmt::format("{} bytes, but the header announces {}", f.size(),
                                   payload_start + p.header.length + 1));
  }
  const std::uint8_t total = xor_of(f.first(f.size() - 1));
  if (total != f.back()) {
    return codec_error(fmt::format("packet checksum {:02X}, expected {:02X}", f.back(), total));
  }
  p.payload = f.subspan(payload_start, p.header.length);
  return p;
}

tl::expected<ReadRequest, std::string> csr_read(std::uint8_t node, std::uint8_t addr,
                                                std::uint8_t n) {
  if (!is_single_node(node)) {
    return tl::unexpected(
        fmt::format("node 0x{:02X} is not a single node (0x01-0x3F): no multicast, broadcast "
                    "or relay",
                    node));
  }
  if (n < 1 || n > kMaxReadLength) {
    return tl::unexpected(fmt::format("cannot read {} registers (1-{})", n, kMaxReadLength));
  }
  const unsigned end = static_cast<unsigned>(addr) + n;  // one past the last register read
  if (addr < kLowestReadable || end > reg::kTopOfCsr) {
    return tl::unexpected(fmt::format(
        "registers 0x{:02X}-0x{:02X} are outside 0x0E-0xEF, the only range cavemap reads", addr,
        end - 1));
  }
  ByteVector b{kRequestSync1, kRequestSync2, node, static_cast<std::uint8_t>(kFlagCsrRead | n),
               addr,          0x00};
  b.push_back(xor_of(b));
  b.push_back(0x00);  // the XOR of an empty payload (the header XORs to zero with its checksum)
  return ReadRequest(std::move(b));
}

std::string why_not_csr_read(Bytes b, std::uint8_t node) {
  if (b.size() >= kHeaderSize && b[0] == kRequestSync1 && b[1] == kRequestSync2) {
    // Say what the request would have done, most dangerous first.
    if (b[5] != 0) {
      return fmt::format("a write: LENGTH {} at register 0x{:02X} (node 0x{:02X}, FLAGS 0x{:02X})",
                         b[5], b[4], b[2], b[3]);
    }
    if (is_forbidden_address(b[4])) {
      return fmt::format("names forbidden register 0x{:02X}", b[4]);
    }
    if (!is_single_node(b[2])) return fmt::format("not a single node: 0x{:02X}", b[2]);
    if (b[2] != node) return fmt::format("node 0x{:02X}, expected 0x{:02X}", b[2], node);
    if ((b[3] & kFlagCsrRead) == 0 || b[3] == kFlagCsrRead) {
      return fmt::format("FLAGS 0x{:02X} is not a read of n registers (0x81-0xFF)", b[3]);
    }
  }
  if (is_csr_read(b, node)) return {};
  return fmt::format("not a CSR read request: {}", hex_dump(b));
}

bool is_csr_read(Bytes b, std::uint8_t node) {
  if (b.size() != kHeaderSize + 1) return false;
  if ((b[3] & kFlagCsrRead) == 0 || b[2] != node) return false;
  const auto expected = csr_read(b[2], b[4], static_cast<std::uint8_t>(b[3] & kMaxReadLength));
  return expected && std::equal(b.begin(), b.end(), expected->bytes().begin());
}

ByteVector encode_response(std::uint8_t node, std::uint8_t flags, std::uint8_t addr,
                           std::uint8_t device_type, Bytes data) {
  const std::size_t length = data.size() + 1;  // LENGTH counts the device type byte
  ByteVector b{kResponseSync1,
               kResponseSync2,
               node,
               flags,
               addr,
               length < kLengthExtended ? static_cast<std::uint8_t>(length) : kLengthExtended};
  b.push_back(xor_of(b));
  if (length >= kLengthExtended) {
    put_u16le(b, static_cast<std::uint16_t>(length));
    b.push_back(static_cast<std::uint8_t>(b[7] ^ b[8]));
  }
  b.push_back(device_type);
  b.insert(b.end(), data.begin(), data.end());
  b.push_back(xor_of(b));
  return b;
}

}  // namespace cavemap::protocol::videoray::pro4
