// seanet_decode: framing + decoding throughput of recorded-like SeaNet head data on one core,
// against a plain memchr scan for '@' over the same bytes (the least any framer must do).
//
// The data imitates the 2017 Micron DST recording (docs/protocols/seanet.md §12): 839-byte 8-bit
// scanlines of 794 bins, a +/-80 degree sector at step 32, intensities from the simulated pool
// scene (so '@', intensity 64, is as common as in real data), an mtAlive now and then. It is fed in
// 64 KiB chunks (a file read by `cavemap decode`) and in the 104-byte chunks the real capture came
// in.

#include <cstring>

#include "bench.hpp"
#include "cavemap/protocol/common/stream_decoder.hpp"
#include "cavemap/protocol/seanet/decoder.hpp"
#include "cavemap/protocol/seanet/framer.hpp"
#include "cavemap/protocol/seanet/head_params.hpp"
#include "cavemap/protocol/seanet/replies.hpp"
#include "cavemap/sim/seanet_motor.hpp"
#include "cavemap/sim/seanet_ping.hpp"
#include "pool_scene.hpp"

namespace cavemap::bench {
namespace {

namespace seanet = protocol::seanet;

protocol::ByteVector recorded_like(std::size_t bytes) {
  seanet::HeadSettings s;  // the 2017 DST's settings
  s.range_m = 50.0;
  s.bins = 794;
  s.continuous = false;
  s.left_limit_deg = -80.0;
  s.right_limit_deg = 80.0;
  s.step = 32;
  s.invert = true;
  const auto plan = seanet::plan_head_command(s, true);
  const seanet::HeadCommand& c = plan->command;
  sim::SeanetMotor motor(sim::SectorTurn::dst);
  motor.configure(c, 3118);
  test::PoolScene::Options po;
  po.radius_m = 30.0;  // a wall inside the 50 m range
  test::PoolScene scene(po);

  // 512 distinct lines, then repeated: generation is not what is measured.
  std::vector<protocol::ByteVector> lines;
  for (std::uint64_t i = 0; i < 512; ++i) {
    const sim::MotorStep step = motor.next();
    protocol::SonarPing p = sim::ping_for_step(c, step, seanet::kHeadTypeDst);
    p.intensities.resize(c.nbins);
    scene.render(sim::scene_request(c, step.bearing, plan->bin_length_m, i), p.intensities);
    lines.push_back(seanet::encode_head_data(p));
  }
  protocol::SonarAlive a;
  a.head_inf = 0xB8;
  const protocol::ByteVector alive = seanet::encode_alive(a);
  protocol::ByteVector out;
  out.reserve(bytes + 1024);
  for (std::size_t i = 0; out.size() < bytes; ++i) {
    const auto& l = lines[i % lines.size()];
    out.insert(out.end(), l.begin(), l.end());
    if (i % 13 == 12) out.insert(out.end(), alive.begin(), alive.end());  // about 1 s apart
  }
  return out;
}

struct CountingSink final : protocol::StreamSink {
  std::uint64_t records = 0;
  std::uint64_t checksum = 0;
  void on_record(protocol::Record&& r) override {
    ++records;
    if (const auto* p = std::get_if<protocol::SonarPing>(&r)) checksum += p->intensities[100];
  }
};

struct FrameCounter final : protocol::FrameSink {
  std::uint64_t frames = 0;
  void on_frame(const protocol::Frame& f) override { frames += f.bytes.size() > 0; }
};

template <class Fn>
void in_chunks(const protocol::ByteVector& data, std::size_t chunk, Fn&& fn) {
  for (std::size_t i = 0; i < data.size(); i += chunk) {
    fn(protocol::Bytes(data).subspan(i, std::min(chunk, data.size() - i)));
  }
}

}  // namespace

CAVEMAP_BENCH(seanet_decode) {
  const std::size_t bytes = ctx.pick<std::size_t>(1 << 20, 32 << 20, 128 << 20);
  const protocol::ByteVector data = recorded_like(bytes);
  const double mb = static_cast<double>(data.size()) / 1e6;
  const int repeats = ctx.pick(1, 3, 5);

  // Best of `repeats` runs of each: a shared machine's noise only ever slows a run down.
  auto best = [&](const std::function<void()>& fn) {
    double t = 1e300;
    for (int i = 0; i < repeats; ++i) t = std::min(t, bench::seconds(fn));
    return t;
  };

  volatile std::uint64_t sink = 0;
  const double t_memchr = best([&] {
    std::uint64_t at = 0;
    in_chunks(data, 64 * 1024, [&](protocol::Bytes c) {
      const std::uint8_t* p = c.data();
      const std::uint8_t* end = p + c.size();
      while ((p = static_cast<const std::uint8_t*>(
                  std::memchr(p, '@', static_cast<std::size_t>(end - p)))) != nullptr) {
        ++at;
        ++p;
      }
    });
    sink = at;
  });

  std::uint64_t frames = 0;
  const double t_framing = best([&] {
    seanet::Framer framer;
    FrameCounter counter;
    in_chunks(data, 64 * 1024, [&](protocol::Bytes c) { framer.feed(c, {}, counter); });
    framer.finish();
    frames = counter.frames;
  });

  std::uint64_t records = 0;
  auto decode = [&](std::size_t chunk) {
    protocol::StreamDecoder stream(seanet::make_framer(), std::make_unique<seanet::Decoder>());
    CountingSink s;
    in_chunks(data, chunk, [&](protocol::Bytes c) { stream.feed(c, {}, s); });
    stream.finish();
    records = s.records;
    sink = s.checksum;
  };
  const double t_decode = best([&] { decode(64 * 1024); });
  const double t_decode_104 = best([&] { decode(104); });

  const double baseline = mb / t_memchr;
  const double decoding = mb / t_decode;
  ctx.row("baseline: memchr scan for '@'", baseline, "MB/s", "same bytes, 64 KiB chunks");
  ctx.row("framing only", mb / t_framing, "MB/s", std::to_string(frames) + " frames");
  ctx.row("framing+decoding, 64 KiB chunks", decoding, "MB/s",
          std::to_string(records) + " records, one core");
  ctx.row("framing+decoding, 104-byte chunks", mb / t_decode_104, "MB/s",
          "the 2017 capture's UDP chunks");
  ctx.row("framing+decoding / baseline", decoding / baseline, "ratio");
  ctx.row("scanlines decoded per second", static_cast<double>(records) / t_decode, "lines/s",
          "a real head sends about 13 (serial-limited)");
  ctx.metric("seanet_decode_mb_per_s", decoding);
  ctx.metric("seanet_decode_baseline_mb_per_s", baseline);
  ctx.note(std::to_string(data.size()) + " bytes of 839-byte scanlines, best of " +
           std::to_string(repeats));
}

}  // namespace cavemap::bench
