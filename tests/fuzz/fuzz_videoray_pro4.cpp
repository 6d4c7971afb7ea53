// The PRO4 framer and decoder on any bytes, in any chunking: never a crash, a hang or an
// unbounded buffer; every frame delivered passes parse_packet (both checksums); every decode
// error says what was wrong; and the safety predicate holds: anything is_csr_read() admits is
// an 8-byte, zero-length read of one node that names no forbidden register.
#include <cstdint>

#include "cavemap/protocol/common/stream_decoder.hpp"
#include "cavemap/protocol/videoray/pro4.hpp"
#include "cavemap/protocol/videoray/pro4_decoder.hpp"

namespace {

namespace p4 = cavemap::protocol::videoray::pro4;
using namespace cavemap::protocol;

struct Sink final : StreamSink {
  std::uint64_t frames = 0, bytes = 0;
  void on_frame(const Frame& f) override {
    ++frames;
    bytes += f.bytes.size();
    if (!p4::parse_packet(f.bytes)) __builtin_trap();
    if (f.bytes.size() > p4::kHeaderSize + p4::kExtendedLengthSize + p4::kMaxPayload + 1) {
      __builtin_trap();
    }
  }
  void on_record(Record&& r) override {
    const auto& t = std::get<RovTelemetry>(r);
    if (t.heading_mag_deg && (*t.heading_mag_deg < 0.0 || *t.heading_mag_deg >= 360.0)) {
      __builtin_trap();
    }
  }
  void on_decode_error(const Frame&, const DecodeError& e) override {
    if (e.message.empty()) __builtin_trap();
  }
};

void check_safety_predicate(Bytes b) {
  for (std::uint8_t node : {std::uint8_t{1}, b.size() > 2 ? b[2] : std::uint8_t{1}}) {
    if (!p4::is_csr_read(b, node)) continue;
    if (b.size() != 8 || b[5] != 0 || !p4::is_single_node(b[2]) || (b[3] & 0x80) == 0) {
      __builtin_trap();
    }
    for (unsigned a = b[4]; a < b[4] + (b[3] & 0x7Fu); ++a) {
      if (p4::is_forbidden_address(a)) __builtin_trap();
    }
    if (!p4::why_not_csr_read(b, node).empty()) __builtin_trap();
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size == 0) return 0;
  const std::size_t piece = 1 + data[0] % 32;  // the first byte chooses the chunking
  const Bytes input(data + 1, size - 1);
  cavemap::protocol::videoray::Pro4Options options;
  options.attitude_scale = (data[0] & 0x80) != 0 ? cavemap::protocol::videoray::AngleScale::degrees
                                                 : cavemap::protocol::videoray::AngleScale::tenths;
  StreamDecoder s(p4::make_framer(), std::make_unique<p4::Decoder>(options));
  Sink sink;
  for (std::size_t i = 0; i < input.size(); i += piece) {
    s.feed(input.subspan(i, std::min(piece, input.size() - i)), {}, sink);
  }
  s.finish();
  const StreamStats st = s.stats();
  if (sink.bytes + st.framer.skipped_bytes != input.size()) __builtin_trap();
  if (st.framer.frames != sink.frames) __builtin_trap();
  // Each stage alone, on the raw input.
  (void)p4::parse_packet(input);
  check_safety_predicate(input);
  p4::Decoder d(options);
  Sink direct;
  (void)d.decode(Frame{input, {}}, direct);
  return 0;
}
