#include "cavemap/protocol/common/bytes.hpp"

namespace cavemap::protocol {

std::string hex_dump(Bytes b, std::size_t max) {
  static constexpr char kDigits[] = "0123456789ABCDEF";
  std::string out;
  const std::size_t n = b.size() < max ? b.size() : max;
  out.reserve(n * 3 + 4);
  for (std::size_t i = 0; i < n; ++i) {
    if (i != 0) out.push_back(' ');
    out.push_back(kDigits[b[i] >> 4]);
    out.push_back(kDigits[b[i] & 0x0F]);
  }
  if (b.size() > max) out += " …";
  return out;
}

ByteVector parse_hex(std::string_view text) {
  ByteVector out;
  int high = -1;
  for (char c : text) {
    int v;
    if (c >= '0' && c <= '9') {
      v = c - '0';
    } else if (c >= 'a' && c <= 'f') {
      v = c - 'a' + 10;
    } else if (c >= 'A' && c <= 'F') {
      v = c - 'A' + 10;
    } else if (c == ' ' || c == '\n' || c == '\t' || c == '\r') {
      continue;
    } else {
      return {};
    }
    if (high < 0) {
      high = v;
    } else {
      out.push_back(static_cast<std::uint8_t>((high << 4) | v));
      high = -1;
    }
  }
  if (high >= 0) return {};
  return out;
}

}  // namespace cavemap::protocol
