// Pose: sonar rays placed per second through the whole pipeline (checks, bounded wait,
// interpolation of every channel, geometry, hand-off), on a synthetic dive with the thesis's
// rates (GPS 1 Hz, tether 5 Hz, ROV telemetry 10 Hz) and pings as fast as they come.
// Baseline, in the same run: copying each ping's bins into a PlacedRay with no pose at all,
// the work no placement can avoid; the ratio says what the pose costs on top.
#include <cmath>
#include <cstdint>
#include <vector>

#include <GeographicLib/LocalCartesian.hpp>

#include "bench.hpp"
#include "cavemap/mapping/pose/pose_pipeline.hpp"
#include "cavemap/protocol/common/log.hpp"

namespace cavemap::bench {

namespace {

struct Dive {
  std::vector<std::pair<const char*, protocol::Record>> records;
  std::size_t pings = 0;
};

// `pings` pings at 50 Hz with the other sources interleaved in time order.
Dive make_dive(std::size_t pings) {
  constexpr std::int64_t kMs = 1'000'000;
  GeographicLib::LocalCartesian enu(36.0455, 14.1945, 38.4);
  Dive d;
  std::uint16_t bearing = 1778;
  for (std::size_t i = 0; i < pings; ++i) {
    const std::int64_t t = 1'000'000'000 + static_cast<std::int64_t>(i) * 20 * kMs;
    const double s = static_cast<double>(t) * 1e-9;
    if (t % (1000 * kMs) == 0) {
      double lat = 0, lon = 0, h = 0;
      enu.Reverse(3.0 * std::sin(s / 100.0), 0.05 * s, 0.0, lat, lon, h);  // drifting
      protocol::GnssFix f;
      f.time = {t, t};
      f.valid = true;
      f.lat_deg = lat;
      f.lon_deg = lon;
      f.hdop = 1.0;
      f.geoid_sep_m = 38.4;
      f.utc = protocol::UtcTimeOfDay{t / kMs};
      d.records.emplace_back("gps", f);
    }
    if (t % (200 * kMs) == 0) {
      protocol::TetherOffset o;
      o.time = {t, t};
      o.valid = true;
      o.dn_m = 20.0 + 10.0 * std::sin(s / 30.0);  // in and out along the tunnel
      o.de_m = 5.0;
      o.dd_m = 10.0;
      o.frame = 'T';
      d.records.emplace_back("tether", o);
    }
    if (t % (100 * kMs) == 0) {
      protocol::RovTelemetry r;
      r.time = {t, t};
      r.depth_m = 10.0 + 2.0 * std::sin(s / 20.0);
      r.heading_true_deg = static_cast<double>(i % 360);
      d.records.emplace_back("rov", r);
    }
    protocol::SonarPing p;
    p.time = {t + 5 * kMs, t + 5 * kMs};
    p.bearing = bearing;
    bearing = static_cast<std::uint16_t>(bearing >= 4622 ? 1778 : bearing + 32);
    p.bin_length_m = 0.0638;
    p.intensities.assign(794, 17);  // the Micron DST's 50 m range (docs/protocols/seanet.md §7)
    p.mounting.orientation = protocol::SonarOrientation::vertical_athwartships;
    d.records.emplace_back("sonar", std::move(p));
    ++d.pings;
  }
  return d;
}

}  // namespace

CAVEMAP_BENCH(pose_place) {
  log::configure(spdlog::level::warn, log::Style::plain);
  const std::size_t n = ctx.pick<std::size_t>(2'000, 100'000, 500'000);
  const Dive dive = make_dive(n);

  std::uint64_t placed = 0;
  double checksum = 0.0;
  mapping::pose::PosePipeline pipeline({});
  pipeline.add_ray_sink([&](const mapping::PlacedRay& r) {
    ++placed;
    checksum += r.origin.x;
  });
  const double pose_s = bench::seconds([&] {
    for (const auto& [device, record] : dive.records) pipeline.ingest(device, record);
    pipeline.flush();
  });

  std::uint64_t copied = 0;
  const double copy_s = bench::seconds([&] {
    for (const auto& [device, record] : dive.records) {
      const auto* p = std::get_if<protocol::SonarPing>(&record);
      if (p == nullptr) continue;
      mapping::PlacedRay r;
      r.time_ns = p->time.utc_ns;
      r.bin_length_m = p->bin_length_m;
      r.intensities = p->intensities;
      copied += r.intensities.size() != 0 ? 1u : 0u;
      checksum += static_cast<double>(r.intensities.back());
    }
  });

  const double pose_rate = static_cast<double>(placed) / pose_s;
  const double copy_rate = static_cast<double>(copied) / copy_s;
  ctx.row("rays placed", pose_rate / 1e3, "k rays/s", "full pipeline, 794-bin pings");
  ctx.row("baseline: bins copied", copy_rate / 1e3, "k rays/s", "no pose");
  ctx.row("pose cost", copy_rate / pose_rate, "x baseline", "time per ray vs copying it");
  ctx.row("placed / pings", static_cast<double>(placed) / static_cast<double>(dive.pings), "",
          checksum != 0.0 ? "all sources present: should be 1" : "");
  ctx.metric("pose_rays_per_s", pose_rate);
  ctx.metric("pose_cost_vs_copy", copy_rate / pose_rate);
}

}  // namespace cavemap::bench
