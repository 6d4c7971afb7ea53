// The Pro III framer and decoder on any bytes, in any chunking: never a crash, a hang or an
// unbounded buffer; every frame delivered is a range-checked reply or control packet; every
// decode error says what was wrong; the counters add up.
#include <cstdint>
#include <cstdlib>

#include "cavemap/protocol/common/stream_decoder.hpp"
#include "cavemap/protocol/videoray/pro3.hpp"

namespace {

namespace p3 = cavemap::protocol::videoray::pro3;
using namespace cavemap::protocol;

struct Sink final : StreamSink {
  std::uint64_t frames = 0, bytes = 0;
  void on_frame(const Frame& f) override {
    ++frames;
    bytes += f.bytes.size();
    if (!p3::classify_frame(f.bytes)) __builtin_trap();
  }
  void on_record(Record&& r) override {
    const auto& t = std::get<RovTelemetry>(r);
    if (!t.heading_mag_deg || *t.heading_mag_deg < 0.0 || *t.heading_mag_deg >= 360.0) {
      __builtin_trap();
    }
  }
  void on_decode_error(const Frame&, const DecodeError& e) override {
    if (e.message.empty()) __builtin_trap();
  }
};

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size == 0) return 0;
  const std::size_t piece = 1 + data[0] % 16;  // the first byte chooses the chunking
  const Bytes input(data + 1, size - 1);
  StreamDecoder s(p3::make_framer(),
                  std::make_unique<p3::Decoder>(cavemap::protocol::videoray::Pro3Options{}));
  Sink sink;
  std::int64_t t = 0;
  for (std::size_t i = 0; i < input.size(); i += piece) {
    s.feed(input.subspan(i, std::min(piece, input.size() - i)), RxTime{t += 1'000'000, 0}, sink);
  }
  s.finish();
  const StreamStats st = s.stats();
  // Every input byte is in exactly one delivered frame or counted as skipped.
  if (sink.bytes + st.framer.skipped_bytes != input.size()) __builtin_trap();
  if (st.framer.frames != sink.frames) __builtin_trap();
  // The decoder alone, on the raw input as one frame.
  p3::Decoder d(cavemap::protocol::videoray::Pro3Options{});
  Sink direct;
  (void)d.decode(Frame{input, {}}, direct);
  return 0;
}
