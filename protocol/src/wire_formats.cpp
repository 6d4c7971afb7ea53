#include "cavemap/protocol/wire_formats.hpp"

#include <array>

#include "cavemap/protocol/nmea/stream.hpp"
#include "cavemap/protocol/seanet/wire_format.hpp"
#include "cavemap/protocol/videoray/wire_formats.hpp"

namespace cavemap::protocol {
namespace {

// One entry per wire format; each family's header provides its make function.
constexpr std::array kFormats{
    WireFormat{"nmea", "NMEA 0183: GPS, KCF Smart Tether ($PKCFR) and VideoRay Cockpit sentences",
               &nmea::make_stream},
    WireFormat{"gpsd-json", "gpsd's JSON protocol (TPV, ATT), as read from its socket",
               &gpsd::make_stream},
    WireFormat{"seanet", "Tritech SeaNet sonar head, raw serial bytes",
               &seanet::make_stream_decoder},
    WireFormat{"seanet-v4log", "Tritech SeaNet Pro .V4LOG recording",
               &seanet::make_v4log_stream_decoder},
    WireFormat{"videoray-pro3",
               "VideoRay Pro III telemetry replies (and control packets on a merged tap)",
               &videoray::make_pro3_stream},
    WireFormat{"videoray-pro4",
               "VideoRay Pro 4 PRO4 protocol (CSR reads and device-specific replies)",
               &videoray::make_pro4_stream},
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
