// gpsd's JSON framer and decoder on any bytes: never a crash or an unbounded line, errors are
// messages, and a split input gives the same frames.
#include <cstdint>
#include <string>
#include <vector>

#include "cavemap/protocol/nmea/gpsd_json.hpp"

namespace {

using namespace cavemap::protocol;

struct Sink final : FrameSink {
  gpsd::JsonDecoder decoder;
  std::vector<std::string> frames;
  void on_frame(const Frame& f) override {
    if (f.bytes.size() > gpsd::kMaxLine + 1) __builtin_trap();
    frames.emplace_back(as_chars(f.bytes));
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
  gpsd::LineFramer whole;
  Sink a;
  whole.feed(input, {}, a);
  whole.finish();
  const std::size_t cut = size == 0 ? 0 : data[size - 1] % (size + 1);
  gpsd::LineFramer split;
  Sink b;
  split.feed(input.subspan(0, cut), {}, b);
  split.feed(input.subspan(cut), {}, b);
  split.finish();
  if (a.frames != b.frames) __builtin_trap();
  return 0;
}
