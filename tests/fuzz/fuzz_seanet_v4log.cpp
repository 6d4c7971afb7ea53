// The V4LOG reader on any bytes, in any chunks: a record stream or a named error, never a
// crash; every rebuilt packet frames; the wire format built on it survives the same input.
#include <cstdint>

#include "cavemap/protocol/common/config_reader.hpp"
#include "cavemap/protocol/seanet/packet.hpp"
#include "cavemap/protocol/seanet/v4log.hpp"
#include "cavemap/protocol/seanet/wire_format.hpp"

namespace {

using namespace cavemap::protocol;

struct Check final : seanet::v4log::Sink {
  void on_record(const seanet::v4log::Record& r) override {
    if (!seanet::check_framing(r.packet)) __builtin_trap();
    if (r.record.size() != r.packet.size() + 1) __builtin_trap();
  }
};

struct Quiet final : StreamSink {
  void on_record(Record&&) override {}
};

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size == 0) return 0;
  const std::size_t chunk = 1 + std::size_t{data[0]} * 16;
  const Bytes input(data + 1, size - 1);
  seanet::v4log::Parser parser;
  Check sink;
  for (std::size_t i = 0; i < input.size(); i += chunk) {
    auto ok = parser.feed(input.subspan(i, std::min(chunk, input.size() - i)), sink);
    if (!ok && ok.error().message.empty()) __builtin_trap();
  }
  auto end = parser.finish();
  if (!end && end.error().message.empty()) __builtin_trap();

  auto pair = seanet::make_v4log_pair({});
  StreamDecoder stream(std::move(pair.framer), std::move(pair.decoder));
  Quiet quiet;
  stream.feed(input, {}, quiet);
  stream.finish();
  return 0;
}
