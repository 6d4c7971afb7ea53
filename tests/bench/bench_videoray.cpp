// VideoRay framing + decoding throughput, with a plain XOR pass over the same bytes as the
// baseline measured in the same run (the least any framer must do: look at every byte once).
// The links run at 9600 and 115200 baud (about 1 and 11.5 kB/s), so the figure that matters is
// the headroom: how many links' worth of bytes one core can frame per second.

#include <cstdint>

#include "bench.hpp"
#include "cavemap/protocol/common/stream_decoder.hpp"
#include "cavemap/protocol/videoray/pro3.hpp"
#include "cavemap/protocol/videoray/pro4.hpp"
#include "cavemap/protocol/videoray/pro4_decoder.hpp"

namespace {

using namespace cavemap::protocol;
namespace vr = cavemap::protocol::videoray;

struct RecordCounter final : StreamSink {
  std::uint64_t records = 0;
  void on_record(Record&&) override { ++records; }
};

double xor_pass_mb_per_s(const ByteVector& bytes, int passes) {
  volatile std::uint8_t sink = 0;
  const double s = cavemap::bench::seconds([&] {
    for (int p = 0; p < passes; ++p) {
      std::uint8_t x = 0;
      for (std::uint8_t b : bytes) x ^= b;
      sink = static_cast<std::uint8_t>(sink ^ x);
    }
  });
  return static_cast<double>(bytes.size()) * passes / s / 1e6;
}

double stream_mb_per_s(const ByteVector& bytes, int passes,
                       const std::function<std::unique_ptr<StreamDecoder>()>& make,
                       std::uint64_t& records) {
  constexpr std::size_t kChunk = 4096;  // what a serial read hands the session
  RecordCounter sink;
  const double s = cavemap::bench::seconds([&] {
    for (int p = 0; p < passes; ++p) {
      auto d = make();
      for (std::size_t i = 0; i < bytes.size(); i += kChunk) {
        d->feed(Bytes(bytes).subspan(i, std::min(kChunk, bytes.size() - i)), {}, sink);
      }
      d->finish();
    }
  });
  records = sink.records;
  return static_cast<double>(bytes.size()) * passes / s / 1e6;
}

void report(cavemap::bench::Context& ctx, const char* name, const ByteVector& bytes, double baud,
            const std::function<std::unique_ptr<StreamDecoder>()>& make) {
  const int passes = ctx.pick(1, 20, 100);
  std::uint64_t records = 0;
  const double framed = stream_mb_per_s(bytes, passes, make, records);
  const double baseline = xor_pass_mb_per_s(bytes, passes);
  const std::string n(name);
  ctx.row(n + " framing+decoding", framed, "MB/s", std::to_string(records) + " records");
  ctx.row(n + " XOR pass (baseline)", baseline, "MB/s", "same bytes");
  ctx.row(n + " ratio to baseline", framed / baseline, "x");
  ctx.row(n + " headroom", framed * 1e6 / (baud / 10.0), "links", "at the link's baud, 8N1");
  ctx.metric("videoray_" + n + "_mb_per_s", framed);
}

}  // namespace

CAVEMAP_BENCH(videoray_framing) {
  const std::size_t replies = ctx.pick<std::size_t>(2'000, 100'000, 400'000);
  // Pro III: a merged tap, a control packet before every reply, heading and depth moving.
  ByteVector pro3;
  for (std::size_t i = 0; i < replies; ++i) {
    const ByteVector control{0x23, 0x31, 0x28, 0x31, 0x02, 0x10, 0x00, 0x00};
    pro3.insert(pro3.end(), control.begin(), control.end());
    const auto r = vr::pro3::encode_reply({static_cast<std::uint16_t>((i / 8) % 360),
                                           static_cast<std::uint16_t>(500 + (i / 64) % 100)});
    pro3.insert(pro3.end(), r.begin(), r.end());
  }
  report(ctx, "pro3", pro3, 9600, [] {
    return std::make_unique<StreamDecoder>(vr::pro3::make_framer(),
                                           std::make_unique<vr::pro3::Decoder>(vr::Pro3Options{}));
  });
  // Pro 4: polling traffic with the adapter's echo: a read request, then its 17-byte reply.
  ByteVector pro4;
  const auto request = vr::pro4::csr_read(1, 0x66, 8)->bytes();
  for (std::size_t i = 0; i < replies; ++i) {
    pro4.insert(pro4.end(), request.begin(), request.end());
    ByteVector regs;
    for (int v : {1113 + static_cast<int>(i % 50), static_cast<int>((i * 3) % 3600), -15, 20}) {
      put_u16le(regs, static_cast<std::uint16_t>(v));
    }
    const auto r = vr::pro4::encode_response(1, 0x80, 0x66, 1, regs);
    pro4.insert(pro4.end(), r.begin(), r.end());
  }
  report(ctx, "pro4", pro4, 115200, [] {
    return std::make_unique<StreamDecoder>(vr::pro4::make_framer(),
                                           std::make_unique<vr::pro4::Decoder>(vr::Pro4Options{}));
  });
}
