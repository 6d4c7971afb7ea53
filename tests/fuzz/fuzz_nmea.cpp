// The NMEA framer and decoder on any bytes: never a crash, every byte accounted for (in a
// delivered frame or skipped), the same frames whichever way the input is split, and every
// decode error a non-empty message.
#include <cstdint>
#include <string>
#include <vector>

#include "cavemap/protocol/nmea/decoder.hpp"
#include "cavemap/protocol/nmea/framer.hpp"

namespace {

using namespace cavemap::protocol;

struct Sink final : FrameSink {
  nmea::NmeaDecoder decoder;
  std::vector<std::string> frames;
  std::size_t framed_bytes = 0;
  void on_frame(const Frame& f) override {
    frames.emplace_back(as_chars(f.bytes));
    framed_bytes += f.bytes.size();
    if (f.bytes.size() > nmea::kMaxSentence + nmea::kMaxTerminator) __builtin_trap();
    struct Records final : RecordSink {
      void on_record(Record&&) override {}
    } records;
    auto r = decoder.decode(f, records);
    if (!r && r.error().message.empty()) __builtin_trap();
  }
};

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const Bytes input(data, size);
  nmea::NmeaFramer whole;
  Sink a;
  whole.feed(input, {}, a);
  whole.finish();
  if (a.framed_bytes + whole.stats().skipped_bytes != size) __builtin_trap();

  // Split at a point chosen by the input itself.
  const std::size_t cut = size == 0 ? 0 : data[0] % (size + 1);
  nmea::NmeaFramer split;
  Sink b;
  split.feed(input.subspan(0, cut), {}, b);
  split.feed(input.subspan(cut), {}, b);
  split.finish();
  if (a.frames != b.frames) __builtin_trap();
  return 0;
}
