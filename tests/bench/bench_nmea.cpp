// NMEA framing and decoding throughput on a simulated u-blox 8 stream (every sentence type it
// sends), against a baseline measured in the same run: splitting the same bytes into lines
// with memchr, the least any NMEA reader must do. A 1 Hz receiver at 115200 baud sends at most
// 11.5 kB/s, so the figure that matters is the margin, not the absolute speed.
#include <cstring>
#include <string>

#include "bench.hpp"
#include "cavemap/protocol/nmea/stream.hpp"
#include "cavemap/sim/gps_receiver.hpp"
#include "trajectories.hpp"

namespace cavemap::bench {
namespace {

struct Count final : protocol::StreamSink {
  std::uint64_t records = 0;
  void on_record(protocol::Record&&) override { ++records; }
};

}  // namespace

CAVEMAP_BENCH(nmea_decode) {
  sim::GpsReceiverOptions o;
  o.model = sim::GpsModel::ublox;
  o.magvar_deg = 2.5;
  sim::GpsSentenceGenerator g(o, test::steaming_boat(20.5, -87.2, 45.0, 2.0));
  std::string stream;
  const int epochs = ctx.pick(20, 2000, 20000);
  for (int t = 0; t < epochs; ++t) {
    for (const auto& s : g.epoch(t)) stream += s;
  }
  const double mb = static_cast<double>(stream.size()) / 1e6;

  std::uint64_t lines = 0;
  const double base = bench::seconds([&] {
    const char* p = stream.data();
    const char* end = p + stream.size();
    while (const void* nl = std::memchr(p, '\n', static_cast<std::size_t>(end - p))) {
      ++lines;
      p = static_cast<const char*>(nl) + 1;
    }
  });
  nlohmann::json none = nlohmann::json::object();
  protocol::ConfigNode options(none, "");
  auto decoder = protocol::nmea::make_stream(options);
  Count sink;
  const double s = bench::seconds([&] {
    decoder->feed(protocol::as_bytes(stream), {}, sink);
    decoder->finish();
  });
  const double mb_per_s = mb / s;
  ctx.row("framing+decoding", mb_per_s, "MB/s", "u-blox 8 sentence set, one core");
  ctx.row("sentences decoded", static_cast<double>(lines) / s / 1e6, "M/s");
  ctx.row("baseline: memchr line split", mb / base, "MB/s");
  ctx.row("ratio to baseline", (mb / base) / mb_per_s, "x slower",
          "checksum, fields, numbers, records");
  ctx.row("margin over 115200 baud", mb_per_s * 1e6 / 11'520.0, "x");
  ctx.metric("nmea_decode_mb_per_s", mb_per_s);
  if (sink.records == 0 || lines == 0) ctx.note("nmea_decode: nothing decoded");
}

}  // namespace cavemap::bench
