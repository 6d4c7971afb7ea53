// The SeaNet framer and decoder on any bytes, split anywhere: no crash, no unbounded buffer,
// every delivered frame a well-formed packet, every byte either in a frame or counted as
// skipped, every decode error a message.
#include <cstdint>
#include <cstdlib>

#include "cavemap/protocol/common/stream_decoder.hpp"
#include "cavemap/protocol/seanet/decoder.hpp"
#include "cavemap/protocol/seanet/framer.hpp"
#include "cavemap/protocol/seanet/packet.hpp"

namespace {

using namespace cavemap::protocol;

struct Check final : StreamSink {
  std::uint64_t frame_bytes = 0;
  void on_frame(const Frame& f) override {
    if (!seanet::check_framing(f.bytes)) __builtin_trap();
    frame_bytes += f.bytes.size();
  }
  void on_record(Record&& r) override {
    if (const auto* p = std::get_if<SonarPing>(&r)) {
      if (p->bearing >= 6400) __builtin_trap();
      if (p->intensities.size() > seanet::kMaxPacketBytes * 2) __builtin_trap();
    }
  }
  void on_decode_error(const Frame&, const DecodeError& e) override {
    if (e.message.empty()) __builtin_trap();
  }
};

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size == 0) return 0;
  // First byte: options and the chunk size, so splits are fuzzed too.
  seanet::DecoderOptions o;
  o.nibble_order =
      (data[0] & 1) != 0 ? seanet::NibbleOrder::low_first : seanet::NibbleOrder::high_first;
  const std::size_t chunk = 1 + (data[0] >> 1);
  const Bytes input(data + 1, size - 1);
  auto framer = std::make_unique<seanet::Framer>();
  const seanet::Framer* f = framer.get();
  StreamDecoder stream(std::move(framer), std::make_unique<seanet::Decoder>(o));
  Check sink;
  for (std::size_t i = 0; i < input.size(); i += chunk) {
    stream.feed(input.subspan(i, std::min(chunk, input.size() - i)), {}, sink);
    if (f->buffered() > seanet::kMaxPacketBytes) __builtin_trap();
  }
  stream.finish();
  const StreamStats s = stream.stats();
  if (sink.frame_bytes + s.framer.skipped_bytes != input.size()) __builtin_trap();
  return 0;
}
