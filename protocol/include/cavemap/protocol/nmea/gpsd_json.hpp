#pragma once
// gpsd's JSON protocol as a GPS source (docs/protocols/nmea-kcf.md, "gpsd JSON"): newline-delimited
// objects, each with a "class". TPV becomes a GnssFix (sentence "TPV"), ATT's heading a
// GnssHeading; VERSION, DEVICES, DEVICE, WATCH, SKY and classes added by later gpsd releases decode
// to nothing. An ERROR object is reported as a decode error carrying gpsd's message.

#include <cstddef>
#include <memory>
#include <string>
#include <string_view>

#include "cavemap/protocol/common/decoder.hpp"
#include "cavemap/protocol/common/framer.hpp"

namespace cavemap::protocol::gpsd {

// GPS_JSON_RESPONSE_MAX: gpsd truncates longer responses, so a longer line is not gpsd's.
inline constexpr std::size_t kMaxLine = 10240;

// The only request cavemap ever sends to gpsd.
inline constexpr std::string_view kWatchRequest = "?WATCH={\"enable\":true,\"json\":true};\n";

// Lines that begin with '{' and end with '}' (before CR LF / LF); others are bad frames.
class LineFramer final : public Framer {
 public:
  void feed(Bytes chunk, RxTime time, FrameSink& sink) override;
  void finish() override;
  void reset() override;
  [[nodiscard]] const FramerStats& stats() const override { return stats_; }

 private:
  void complete(FrameSink& sink);
  std::string line_;
  bool discarding_ = false;  // inside an over-long line: skip to its newline
  RxTime start_time_;
  FramerStats stats_;
};

struct DecoderOptions {
  std::string device;  // take TPV/ATT only from this gpsd device path; empty: any
};

class JsonDecoder final : public FrameDecoder {
 public:
  explicit JsonDecoder(DecoderOptions options = {}) : options_(std::move(options)) {}
  DecodeResult decode(const Frame& frame, RecordSink& out) override;

 private:
  DecoderOptions options_;
};

[[nodiscard]] std::unique_ptr<Framer> make_framer();
[[nodiscard]] std::unique_ptr<FrameDecoder> make_decoder(DecoderOptions options = {});

}  // namespace cavemap::protocol::gpsd
