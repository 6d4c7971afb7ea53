#include "cavemap/protocol/wire_formats.hpp"

#include <array>

#include "cavemap/protocol/nmea/stream.hpp"

namespace cavemap::protocol {
namespace {

// One entry per wire format; each family's header provides its make function.
constexpr std::array kFormats{
    WireFormat{"nmea", "NMEA 0183: GPS, KCF Smart Tether ($PKCFR) and VideoRay Cockpit sentences",
               &nmea::make_stream},
    WireFormat{"gpsd-json", "gpsd's JSON protocol (TPV, ATT), as read from its socket",
               &gpsd::make_stream},
};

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
