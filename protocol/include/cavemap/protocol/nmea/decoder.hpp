#pragma once
// NMEA 0183 sentences into records (docs/protocols/nmea-kcf.md, "Sentences", "$PKCFR";
// docs/protocols/videoray.md, "Cockpit Data Export").
//
// GGA, RMC, GLL -> GnssFix; GSA -> GnssDop; GSV -> GnssSatellites; VTG -> GnssVelocity;
// HDT -> GnssHeading; ZDA -> GnssDateTime; GST -> GnssErrorStats; $PKCFR -> TetherOffset;
// VideoRay Cockpit's $VRDPT, $VRHDG, $VRMTW and $PVRND -> RovTelemetry (source "cockpit").
// Dispatch is on the sentence type, whatever the talker (the talker is kept as data); the
// Cockpit's DPT/HDG/MTW are recognised by their VR talker. Well-formed sentences of other types
// (TXT, AIS, vendors' own) decode to nothing, without an error.
//
// The decoder is stateful in one way: a GGA or GLL carries no date, so once RMC or ZDA has
// given one, it is stamped on later fixes whose time of day is within ten minutes of it (no
// midnight in between), as gpsd reports time only once RMC has supplied the date.

#include <cstdint>
#include <memory>
#include <optional>

#include "cavemap/protocol/common/decoder.hpp"

namespace cavemap::protocol::nmea {

inline constexpr double kMetresPerSecondPerKnot = 1852.0 / 3600.0;
inline constexpr double kMetresPerSecondPerKmh = 1000.0 / 3600.0;
// $PKCFR is at most the standard's 82 characters, line ending included (docs/protocols/nmea-kcf.md,
// "$PKCFR").
inline constexpr std::size_t kMaxPkcfrLength = 82;

class NmeaDecoder final : public FrameDecoder {
 public:
  DecodeResult decode(const Frame& frame, RecordSink& out) override;

  // Well-formed sentences of a type this decoder does not turn into records.
  [[nodiscard]] std::uint64_t unsupported() const { return unsupported_; }

 private:
  void carry_date(GnssFix& fix);
  void remember_date(const std::optional<UtcDate>& date, const std::optional<UtcTimeOfDay>& utc);

  std::optional<UtcDate> date_;
  std::int64_t date_tod_ms_ = 0;
  std::uint64_t unsupported_ = 0;
};

[[nodiscard]] std::unique_ptr<FrameDecoder> make_decoder();

}  // namespace cavemap::protocol::nmea
