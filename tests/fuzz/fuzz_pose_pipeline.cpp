// The pose pipeline on arbitrary record streams: any times (backwards, duplicated, huge), any
// values (NaN, infinities, nonsense), any device. It must never crash, and every ray it hands
// out must be finite, with a unit direction and a non-negative sigma: nonsense never reaches
// the map.
#include <cmath>
#include <cstdint>
#include <cstring>
#include <span>

#include "cavemap/mapping/pose/pose_pipeline.hpp"
#include "cavemap/protocol/common/log.hpp"

namespace {

using namespace cavemap;

// Reads the fuzzer's bytes as a little program; runs out gracefully (zeros).
class Reader {
 public:
  explicit Reader(std::span<const std::uint8_t> data) : data_(data) {}
  [[nodiscard]] bool done() const { return pos_ >= data_.size(); }
  std::uint8_t byte() { return done() ? 0 : data_[pos_++]; }
  std::int64_t i64() {
    std::uint64_t v = 0;
    for (int i = 0; i < 8; ++i) v = (v << 8) | byte();
    return static_cast<std::int64_t>(v);
  }
  // Mostly plausible numbers around `scale` (so deep paths are reached), sometimes any double.
  double number(double scale) {
    const std::uint8_t mode = byte();
    if (mode < 200) return (static_cast<double>(static_cast<std::int8_t>(byte())) / 64.0) * scale;
    if (mode < 230) return static_cast<double>(mode - 200) * scale;
    std::uint64_t bits = static_cast<std::uint64_t>(i64());
    double d = 0.0;
    std::memcpy(&d, &bits, sizeof d);
    return d;
  }
  std::optional<double> maybe(double scale) {
    if (byte() < 32) return std::nullopt;
    return number(scale);
  }

 private:
  std::span<const std::uint8_t> data_;
  std::size_t pos_ = 0;
};

void check(const mapping::PlacedRay& r) {
  const auto finite = [](mapping::Vec3 v) {
    return std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z);
  };
  if (!finite(r.origin) || !finite(r.direction) || !finite(r.plane_normal)) __builtin_trap();
  if (std::abs(mapping::norm(r.direction) - 1.0) > 1e-9) __builtin_trap();
  if (!std::isfinite(r.sigma_m) || r.sigma_m < 0.0) __builtin_trap();
  if (!std::isfinite(r.bin_length_m) || r.bin_length_m <= 0.0 || r.intensities.empty()) {
    __builtin_trap();
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const bool quiet = [] {
    log::configure(spdlog::level::off, log::Style::plain);
    return true;
  }();
  (void)quiet;
  Reader in(std::span(data, size));
  mapping::pose::PoseConfig config;
  const std::uint8_t setup = in.byte();
  config.tether.mode = static_cast<mapping::pose::TetherMode>(setup % 3);
  if ((setup & 0x04) != 0) {
    config.anchor = mapping::pose::GeoAnchor{36.0, 14.0, 40.0, true, "config", 0};
  }
  if ((setup & 0x08) != 0) config.boat.position = mapping::pose::BoatPositionSource::fixed;
  if ((setup & 0x10) != 0) config.boat.lever_arm_forward_m = 2.0;
  if ((setup & 0x20) != 0) config.declination_deg = 5.0;
  config.max_pending_pings = 1u + in.byte();
  mapping::pose::PosePipeline pipeline(config);
  pipeline.add_ray_sink(check);

  std::int64_t t = 1'000'000'000;
  while (!in.done()) {
    const std::uint8_t op = in.byte();
    // Mostly forward in time, sometimes back, sometimes anywhere.
    const std::uint8_t step = in.byte();
    if (step < 240) {
      t += static_cast<std::int64_t>(step) * 10'000'000;
    } else if (step < 250) {
      t -= static_cast<std::int64_t>(step - 239) * 10'000'000;
    } else {
      t = in.i64() / 2;  // anywhere, but with room left for the steps above
    }
    const protocol::RxTime rx{t, t};
    switch (op % 8) {
      case 0:
      case 1: {
        protocol::GnssFix f;
        f.time = rx;
        f.valid = in.byte() > 20;
        f.lat_deg = 36.0 + in.number(0.001);
        f.lon_deg = 14.0 + in.number(0.001);
        f.hdop = in.maybe(2.0);
        f.geoid_sep_m = in.maybe(40.0);
        f.speed_mps = in.maybe(1.0);
        f.course_deg = in.maybe(180.0);
        f.magvar_deg = in.maybe(5.0);
        if (in.byte() < 128) f.utc = protocol::UtcTimeOfDay{in.byte()};
        pipeline.ingest(op % 8 == 0 ? "gps" : "tether", f);
        break;
      }
      case 2: {
        protocol::GnssHeading h;
        h.time = rx;
        h.true_deg = in.number(180.0);
        pipeline.ingest("gps", h);
        break;
      }
      case 3: {
        const char frames[] = {'T', 'M', 'B', 'X'};
        protocol::TetherOffset o;
        o.time = rx;
        o.valid = in.byte() > 20;
        o.dn_m = in.number(30.0);
        o.de_m = in.number(30.0);
        o.dd_m = in.number(10.0);
        o.frame = frames[in.byte() % 4];
        pipeline.ingest("tether", o);
        break;
      }
      case 4: {
        protocol::RovTelemetry r;
        r.time = rx;
        r.depth_m = in.maybe(10.0);
        r.heading_true_deg = in.maybe(180.0);
        r.heading_mag_deg = in.maybe(180.0);
        r.pitch_deg = in.maybe(10.0);
        r.roll_deg = in.maybe(10.0);
        pipeline.ingest("rov", r);
        break;
      }
      case 5: {
        protocol::SonarPing p;
        p.time = rx;
        p.bearing = static_cast<std::uint16_t>((in.byte() << 8) | in.byte());
        p.head_status = in.byte() < 8 ? protocol::SonarPing::kStatusMotErr : 0;
        p.bin_length_m = in.number(0.05);
        p.intensities.assign(in.byte() % 8, 17);
        p.mounting.orientation = static_cast<protocol::SonarOrientation>(in.byte() % 4);
        p.mounting.inverted = (in.byte() & 1) != 0;
        p.mounting.offset_forward_m = in.number(0.5);
        p.mounting.bearing_offset_deg = in.number(10.0);
        pipeline.ingest("sonar", p);
        break;
      }
      case 6:
        pipeline.advance(t);
        break;
      default: {
        protocol::GnssVelocity v;
        v.time = rx;
        v.course_true_deg = in.maybe(180.0);
        v.speed_mps = in.maybe(1.0);
        pipeline.ingest("gps", v);
        break;
      }
    }
    // Whatever came in, the state's own numbers are finite when it is known.
    if (const auto s = pipeline.state_now()) {
      if (!std::isfinite(s->position.x) || !std::isfinite(s->position.z) ||
          !std::isfinite(s->heading_deg) || !std::isfinite(s->sigma_m())) {
        __builtin_trap();
      }
    }
  }
  pipeline.flush();
  if (pipeline.pending() != 0) __builtin_trap();
  return 0;
}
