#pragma once
// Byte views and little-endian field access for wire formats.

#include <cstddef>
#include <cstdint>
#include <span>
#include <string>
#include <string_view>
#include <vector>

namespace cavemap::protocol {

using Bytes = std::span<const std::uint8_t>;
using ByteVector = std::vector<std::uint8_t>;

// Callers check the length first: these read exactly the bytes named and never past the span.
[[nodiscard]] inline std::uint16_t read_u16le(Bytes b, std::size_t off) {
  return static_cast<std::uint16_t>(b[off] | (b[off + 1] << 8));
}
[[nodiscard]] inline std::int16_t read_i16le(Bytes b, std::size_t off) {
  return static_cast<std::int16_t>(read_u16le(b, off));
}
[[nodiscard]] inline std::uint32_t read_u32le(Bytes b, std::size_t off) {
  return static_cast<std::uint32_t>(b[off]) | (static_cast<std::uint32_t>(b[off + 1]) << 8) |
         (static_cast<std::uint32_t>(b[off + 2]) << 16) |
         (static_cast<std::uint32_t>(b[off + 3]) << 24);
}

inline void put_u16le(ByteVector& out, std::uint16_t v) {
  out.push_back(static_cast<std::uint8_t>(v & 0xFF));
  out.push_back(static_cast<std::uint8_t>(v >> 8));
}
inline void put_u32le(ByteVector& out, std::uint32_t v) {
  for (int i = 0; i < 4; ++i) out.push_back(static_cast<std::uint8_t>((v >> (8 * i)) & 0xFF));
}

[[nodiscard]] inline Bytes as_bytes(std::string_view s) {
  return {reinterpret_cast<const std::uint8_t*>(s.data()), s.size()};
}
[[nodiscard]] inline std::string_view as_chars(Bytes b) {
  return {reinterpret_cast<const char*>(b.data()), b.size()};
}

// "40 30 30 ..." for log lines and error messages; at most `max` bytes, then "…".
[[nodiscard]] std::string hex_dump(Bytes b, std::size_t max = 32);

// Parses "40 30 30 38" / "40303038" (whitespace ignored, either case). Empty on a bad digit.
[[nodiscard]] ByteVector parse_hex(std::string_view text);

}  // namespace cavemap::protocol
