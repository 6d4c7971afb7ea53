#include "cavemap/protocol/nmea/gpsd_json.hpp"

#include <cmath>
#include <cstdio>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

namespace cavemap::protocol::gpsd {
namespace {

using nlohmann::json;

class JsonError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// gpsd never sends null: an absent key means unknown (docs/protocols/nmea-kcf.md, "gpsd JSON").
std::optional<double> number(const json& o, const char* cls, const char* key, double min,
                             double max) {
  const auto it = o.find(key);
  if (it == o.end()) return std::nullopt;
  if (!it->is_number())
    throw JsonError(fmt::format("{}.{}: {} is not a number", cls, key, it->dump()));
  const double v = it->get<double>();
  if (!std::isfinite(v) || v < min || v > max) {
    throw JsonError(fmt::format("{}.{}: {} is out of range ({}..{})", cls, key, v, min, max));
  }
  return v;
}

bool digits(std::string_view s, std::size_t from, std::size_t n) {
  if (s.size() < from + n) return false;
  for (std::size_t i = from; i < from + n; ++i) {
    if (s[i] < '0' || s[i] > '9') return false;
  }
  return true;
}
int value(std::string_view s, std::size_t from, std::size_t n) {
  int v = 0;
  for (std::size_t i = from; i < from + n; ++i) v = v * 10 + (s[i] - '0');
  return v;
}

// "2004-03-11T16:00:12.710Z" (ISO 8601, UTC, gpsd's only form).
void parse_time(std::string_view s, GnssFix& fix) {
  const bool shape = digits(s, 0, 4) && s.size() >= 20 && s[4] == '-' && digits(s, 5, 2) &&
                     s[7] == '-' && digits(s, 8, 2) && s[10] == 'T' && digits(s, 11, 2) &&
                     s[13] == ':' && digits(s, 14, 2) && s[16] == ':' && digits(s, 17, 2) &&
                     s.back() == 'Z';
  if (!shape) throw JsonError(fmt::format("TPV.time: \"{}\" is not yyyy-mm-ddThh:mm:ss[.s]Z", s));
  int ms = 0;
  if (s[19] == '.') {
    const std::string_view frac = s.substr(20, s.size() - 21);
    if (!digits(frac, 0, frac.size())) {
      throw JsonError(fmt::format("TPV.time: \"{}\" has a bad fraction", s));
    }
    for (std::size_t k = 0; k < 3; ++k) ms = ms * 10 + (k < frac.size() ? frac[k] - '0' : 0);
  } else if (s.size() != 20) {
    throw JsonError(fmt::format("TPV.time: \"{}\" is not yyyy-mm-ddThh:mm:ss[.s]Z", s));
  }
  const UtcDate date{value(s, 0, 4), value(s, 5, 2), value(s, 8, 2)};
  const int h = value(s, 11, 2);
  const int m = value(s, 14, 2);
  const int sec = value(s, 17, 2);
  if (date.month < 1 || date.month > 12 || date.day < 1 || date.day > 31 || h > 23 || m > 59 ||
      sec > 60) {
    throw JsonError(fmt::format("TPV.time: \"{}\" is not a date and time", s));
  }
  fix.date = date;
  fix.utc = UtcTimeOfDay{((h * 60 + m) * 60 + sec) * std::int64_t{1000} + ms};
}

// TPV "status" to GGA's quality scale: 2 DGPS, 3 RTK fixed, 4 RTK float, 5/6 dead reckoning,
// 8 simulated (gpsd's include/gps.h STATUS_*); a plain fix is 1.
std::optional<int> quality_from(int mode, std::optional<double> status) {
  if (mode < 2) return 0;
  if (!status) return 1;
  switch (static_cast<int>(*status)) {
    case 2:
      return 2;
    case 3:
      return 4;
    case 4:
      return 5;
    case 5:
    case 6:
      return 6;
    case 8:
      return 8;
    default:
      return 1;
  }
}

bool from_other_device(const json& o, const DecoderOptions& options) {
  if (options.device.empty()) return false;
  const auto it = o.find("device");
  return it == o.end() || !it->is_string() || it->get<std::string>() != options.device;
}

GnssFix decode_tpv(const json& o, RxTime t) {
  GnssFix fix;
  fix.time = t;
  fix.sentence = "TPV";
  const auto mode = number(o, "TPV", "mode", 0, 3);
  if (!mode) throw JsonError("TPV: no \"mode\" (gpsd always sends it)");
  const int m = static_cast<int>(*mode);
  fix.valid = m >= 2;
  if (const auto it = o.find("time"); it != o.end()) {
    if (!it->is_string()) throw JsonError(fmt::format("TPV.time: {} is not a string", it->dump()));
    parse_time(it->get<std::string>(), fix);
  }
  fix.lat_deg = number(o, "TPV", "lat", -90, 90);
  fix.lon_deg = number(o, "TPV", "lon", -180, 180);
  fix.alt_msl_m = number(o, "TPV", "altMSL", -1e5, 1e7);
  if (!fix.alt_msl_m) fix.alt_msl_m = number(o, "TPV", "alt", -1e5, 1e7);  // before gpsd 3.20
  fix.geoid_sep_m = number(o, "TPV", "geoidSep", -1e4, 1e4);
  if (!fix.geoid_sep_m) {
    const auto hae = number(o, "TPV", "altHAE", -1e5, 1e7);
    if (hae && fix.alt_msl_m) fix.geoid_sep_m = *hae - *fix.alt_msl_m;
  }
  fix.speed_mps = number(o, "TPV", "speed", 0, 1e5);
  fix.course_deg = number(o, "TPV", "track", 0, 360);
  fix.magvar_deg = number(o, "TPV", "magvar", -180, 180);
  fix.quality = quality_from(m, number(o, "TPV", "status", 0, 100));
  return fix;
}

}  // namespace

void LineFramer::feed(Bytes chunk, RxTime time, FrameSink& sink) {
  for (std::uint8_t b : chunk) {
    if (discarding_) {
      ++stats_.skipped_bytes;
      if (b == '\n') discarding_ = false;
      continue;
    }
    if (line_.empty()) start_time_ = time;
    line_.push_back(static_cast<char>(b));
    if (b == '\n') {
      complete(sink);
    } else if (line_.size() > kMaxLine) {
      ++stats_.overruns;
      ++stats_.bad_frames;
      stats_.skipped_bytes += line_.size();
      line_.clear();
      discarding_ = true;
    }
  }
}

void LineFramer::complete(FrameSink& sink) {
  std::string_view text = line_;
  while (!text.empty() && (text.back() == '\n' || text.back() == '\r')) text.remove_suffix(1);
  if (text.empty()) {
    stats_.skipped_bytes += line_.size();  // a blank line: nothing to count as bad
  } else if (text.front() == '{' && text.back() == '}') {
    ++stats_.frames;
    sink.on_frame(Frame{as_bytes(line_), start_time_});
  } else {
    ++stats_.bad_frames;
    stats_.skipped_bytes += line_.size();
  }
  line_.clear();
}

void LineFramer::finish() {
  stats_.skipped_bytes += line_.size();
  line_.clear();
  discarding_ = false;
}

void LineFramer::reset() {
  line_.clear();
  discarding_ = false;
}

DecodeResult JsonDecoder::decode(const Frame& frame, RecordSink& out) {
  const json o = json::parse(as_chars(frame.bytes), nullptr, /*allow_exceptions=*/false);
  if (o.is_discarded()) return tl::unexpected(DecodeError{"gpsd: not valid JSON"});
  if (!o.is_object()) return tl::unexpected(DecodeError{"gpsd: not a JSON object"});
  const auto cls_it = o.find("class");
  if (cls_it == o.end() || !cls_it->is_string()) {
    return tl::unexpected(DecodeError{"gpsd: object without a \"class\" string"});
  }
  const std::string& cls = cls_it->get_ref<const std::string&>();
  try {
    if (cls == "TPV") {
      if (from_other_device(o, options_)) return {};
      out.on_record(decode_tpv(o, frame.time));
    } else if (cls == "ATT") {
      if (from_other_device(o, options_)) return {};
      if (auto h = number(o, "ATT", "heading", 0, 360)) {
        out.on_record(GnssHeading{frame.time, "", *h});
      }
    } else if (cls == "ERROR") {
      const auto it = o.find("message");
      return tl::unexpected(DecodeError{fmt::format(
          "gpsd ERROR: {}", it != o.end() && it->is_string() ? it->get<std::string>() : "?")});
    }
  } catch (const JsonError& e) {
    return tl::unexpected(DecodeError{fmt::format("gpsd {}", e.what())});
  }
  return {};
}

std::unique_ptr<Framer> make_framer() {
  return std::make_unique<LineFramer>();
}
std::unique_ptr<FrameDecoder> make_decoder(DecoderOptions options) {
  return std::make_unique<JsonDecoder>(std::move(options));
}

}  // namespace cavemap::protocol::gpsd
