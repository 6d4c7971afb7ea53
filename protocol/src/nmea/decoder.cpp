#include "cavemap/protocol/nmea/decoder.hpp"

#include <cstdlib>

#include "cavemap/protocol/nmea/sentence.hpp"
#include "sentences.hpp"

namespace cavemap::protocol::nmea {
namespace {

// A GGA within this much of the last RMC/ZDA time of day, with no midnight in between, is on
// that date (a receiver's cycle is a second; ten minutes survives a stalled RMC).
constexpr std::int64_t kDateCarryMs = 10 * 60 * 1000;

}  // namespace

DecodeResult NmeaDecoder::decode(const Frame& frame, RecordSink& out) {
  auto split_result = split(frame.bytes);
  if (!split_result) return tl::unexpected(split_result.error());
  const Sentence& s = *split_result;
  const RxTime t = frame.time;
  try {
    const std::string_view type = s.type;
    if (s.encapsulated) {
      ++unsupported_;
    } else if (s.proprietary) {
      if (type == "PKCFR") {
        out.on_record(detail::decode_pkcfr(s, t));
      } else if (type == "PVRND") {
        out.on_record(detail::decode_pvrnd(s, t));
      } else {
        ++unsupported_;
      }
    } else if (type == "GGA" || type == "GLL") {
      GnssFix fix = type == "GGA" ? detail::decode_gga(s, t) : detail::decode_gll(s, t);
      carry_date(fix);
      out.on_record(std::move(fix));
    } else if (type == "RMC") {
      GnssFix fix = detail::decode_rmc(s, t);
      remember_date(fix.date, fix.utc);
      out.on_record(std::move(fix));
    } else if (type == "GSA") {
      out.on_record(detail::decode_gsa(s, t));
    } else if (type == "GSV") {
      out.on_record(detail::decode_gsv(s, t));
    } else if (type == "VTG") {
      out.on_record(detail::decode_vtg(s, t));
    } else if (type == "HDT") {
      if (auto h = detail::decode_hdt(s, t)) out.on_record(std::move(*h));
    } else if (type == "ZDA") {
      GnssDateTime z = detail::decode_zda(s, t);
      remember_date(z.date, z.utc);
      out.on_record(std::move(z));
    } else if (type == "GST") {
      out.on_record(detail::decode_gst(s, t));
    } else if (s.talker == "VR" && type == "DPT") {
      out.on_record(detail::decode_vrdpt(s, t));
    } else if (s.talker == "VR" && type == "HDG") {
      out.on_record(detail::decode_vrhdg(s, t));
    } else if (s.talker == "VR" && type == "MTW") {
      out.on_record(detail::decode_vrmtw(s, t));
    } else {
      ++unsupported_;
    }
  } catch (const FieldError& e) {
    return tl::unexpected(DecodeError{e.what()});
  }
  return {};
}

void NmeaDecoder::remember_date(const std::optional<UtcDate>& date,
                                const std::optional<UtcTimeOfDay>& utc) {
  if (!date || !utc) return;
  date_ = date;
  date_tod_ms_ = utc->ms;
}

void NmeaDecoder::carry_date(GnssFix& fix) {
  if (!date_ || !fix.utc || fix.date) return;
  if (std::llabs(fix.utc->ms - date_tod_ms_) <= kDateCarryMs) fix.date = date_;
}

std::unique_ptr<FrameDecoder> make_decoder() {
  return std::make_unique<NmeaDecoder>();
}

}  // namespace cavemap::protocol::nmea
