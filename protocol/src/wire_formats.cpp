#include "cavemap/protocol/wire_formats.hpp"

#include <array>

namespace cavemap::protocol {
namespace {

// One entry per wire format; each family's header provides its make function.
constexpr std::array<WireFormat, 0> kFormats{};

}  // namespace

std::span<const WireFormat> wire_formats() {
  return kFormats;
}

const WireFormat* find_wire_format(std::string_view name) {
  for (const WireFormat& f : kFormats) {
    if (f.name == name) return &f;
  }
  return nullptr;
}

}  // namespace cavemap::protocol
