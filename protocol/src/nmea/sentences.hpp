#pragma once
// One function per sentence type (internal to the NMEA decoder). Each throws FieldError naming
// the field that is wrong; the decoder turns that into a DecodeError.

#include <optional>

#include "cavemap/protocol/nmea/sentence.hpp"
#include "cavemap/protocol/records.hpp"

namespace cavemap::protocol::nmea::detail {

GnssFix decode_gga(const Sentence& s, RxTime t);
GnssFix decode_rmc(const Sentence& s, RxTime t);
GnssFix decode_gll(const Sentence& s, RxTime t);
GnssDop decode_gsa(const Sentence& s, RxTime t);
GnssSatellites decode_gsv(const Sentence& s, RxTime t);
GnssVelocity decode_vtg(const Sentence& s, RxTime t);
std::optional<GnssHeading> decode_hdt(const Sentence& s, RxTime t);  // none if empty
GnssDateTime decode_zda(const Sentence& s, RxTime t);
GnssErrorStats decode_gst(const Sentence& s, RxTime t);
TetherOffset decode_pkcfr(const Sentence& s, RxTime t);

// VideoRay Cockpit's data export (docs/protocols/videoray.md, "Cockpit Data Export").
RovTelemetry decode_vrdpt(const Sentence& s, RxTime t);
RovTelemetry decode_vrhdg(const Sentence& s, RxTime t);
RovTelemetry decode_vrmtw(const Sentence& s, RxTime t);
RovTelemetry decode_pvrnd(const Sentence& s, RxTime t);

// Throws unless the sentence has at least `n` fields ("GGA: 3 fields, at least 6 expected").
void require_fields(const Sentence& s, std::size_t n);

}  // namespace cavemap::protocol::nmea::detail
