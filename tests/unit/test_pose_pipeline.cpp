// Ray placement: the bounded wait, each ray at its own time, unknowns, ordering, bounds, and
// the ping rejection paths.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <optional>
#include <string>
#include <vector>

#include "cavemap/mapping/pose/angles.hpp"
#include "cavemap/mapping/pose/pose_pipeline.hpp"
#include "pose_test_records.hpp"

using namespace cavemap;
using namespace cavemap::mapping::pose;
using namespace cavemap::test::pose;
using Kind = IngestOutcome::Kind;

namespace {

constexpr double kPipelineInf = std::numeric_limits<double>::infinity();

constexpr double kPipelineLat0 = 36.0455;
constexpr double kPipelineLon0 = 14.1945;
constexpr double kPipelineGeoid = 38.4;

// Absolute tether mode with a configured anchor: the ROV's position comes straight from the
// tether fixes, so a test sets it in metres.
PoseConfig absolute_config() {
  PoseConfig c;
  c.anchor = GeoAnchor{kPipelineLat0, kPipelineLon0, kPipelineGeoid, true, "config", 0};
  c.tether.mode = TetherMode::absolute;
  return c;
}

protocol::GnssFix rov_fix(std::int64_t t, double east, double north) {
  const Geo g = offset_geo(kPipelineLat0, kPipelineLon0, kPipelineGeoid, east, north);
  return fix(t, g.lat, g.lon, kPipelineGeoid);
}

struct Collector {
  std::vector<mapping::PlacedRay> rays;
  RaySink sink() {
    return [this](const mapping::PlacedRay& r) { rays.push_back(r); };
  }
};

}  // namespace

TEST(PosePipeline, ARayWaitsForTheMeasurementsAfterItThenIsInterpolated) {
  PosePipeline p(absolute_config());
  Collector c;
  p.add_ray_sink(c.sink());
  p.ingest("tether", rov_fix(0, 0.0, 0.0));
  p.ingest("rov", rov(0, 10.0, 90.0));
  EXPECT_EQ(p.ingest("sonar", ping(500 * kMs, 3200)).kind, Kind::accepted);
  EXPECT_EQ(p.pending(), 1u);
  p.ingest("tether", rov_fix(kSecond, 1.0, 0.0));
  EXPECT_EQ(p.pending(), 1u);  // the ROV has not reported past the ping yet
  EXPECT_TRUE(c.rays.empty());
  p.ingest("rov", rov(kSecond, 11.0, 90.0));
  ASSERT_EQ(c.rays.size(), 1u);
  EXPECT_EQ(p.pending(), 0u);
  const mapping::PlacedRay& r = c.rays[0];
  EXPECT_NEAR(r.origin.x, 0.5, 1e-6);  // halfway, not held at either end
  EXPECT_NEAR(r.origin.y, 0.0, 1e-6);
  EXPECT_NEAR(r.origin.z, -10.5, 1e-12);
  EXPECT_NEAR(r.direction.x, 1.0, 1e-12);  // heading east, beam ahead
  EXPECT_EQ(r.time_ns, kUtcEpochNs + 500 * kMs);
  EXPECT_DOUBLE_EQ(r.bin_length_m, 0.0638);
  EXPECT_EQ(r.intensities.size(), 794u);
  EXPECT_NEAR(r.sigma_m, p.last_placed_state()->sigma_m(), 1e-12);
  EXPECT_NEAR(r.sigma_m, std::hypot(1.5 + 0.05 * 0.0 + 1.5 * 0.5, 0.1 + 1.0 * 0.5), 1e-9);
  EXPECT_EQ(p.rays().waited_out, 0u);
}

TEST(PosePipeline, TheWaitIsBoundedAndThenTheStateIsHeld) {
  PosePipeline p(absolute_config());  // max_wait_ms 1500
  Collector c;
  p.add_ray_sink(c.sink());
  p.ingest("tether", rov_fix(0, 0.0, 0.0));
  p.ingest("rov", rov(0, 10.0, 90.0));
  p.ingest("sonar", ping(200 * kMs, 3200));
  p.advance(200 * kMs + 1500 * kMs - 1);
  EXPECT_TRUE(c.rays.empty());
  p.advance(200 * kMs + 1500 * kMs);
  ASSERT_EQ(c.rays.size(), 1u);
  EXPECT_EQ(p.rays().waited_out, 1u);
  EXPECT_NEAR(c.rays[0].origin.x, 0.0, 1e-6);
  // Held 0.2 s: sigma grew by the ROV's speed and vertical speed over it.
  EXPECT_NEAR(c.rays[0].sigma_m, std::hypot(1.5 + 1.5 * 0.2, 0.1 + 1.0 * 0.2), 1e-9);
  p.advance(0);  // the clock never runs backwards
  EXPECT_EQ(p.now(), 1700 * kMs);
}

TEST(PosePipeline, BeyondTheHoldLimitARayIsUnknownNotGuessed) {
  PosePipeline p(absolute_config());
  Collector c;
  p.add_ray_sink(c.sink());
  p.ingest("tether", rov_fix(0, 0.0, 0.0));
  p.ingest("rov", rov(0, 10.0, 90.0));
  p.ingest("sonar", ping(3 * kSecond, 3200));  // tether and ROV hold for 2 s
  p.advance(10 * kSecond);
  EXPECT_TRUE(c.rays.empty());
  EXPECT_EQ(p.rays().unknown_total(), 1u);
  EXPECT_EQ(p.rays().unknown[static_cast<std::size_t>(UnknownReason::no_tether)], 1u);
  EXPECT_EQ(p.rays().placed, 0u);

  PosePipeline nothing({});
  nothing.ingest("sonar", ping(kSecond, 3200));
  nothing.flush();
  EXPECT_EQ(nothing.rays().unknown[static_cast<std::size_t>(UnknownReason::no_anchor)], 1u);
}

TEST(PosePipeline, EveryRayOfASweepHasItsOwnPose) {
  // The ROV moves east at 1 m/s and turns at 10°/s while the head sweeps: no ray assumes it
  // stood still during the scan.
  PosePipeline p(absolute_config());
  Collector c;
  p.add_ray_sink(c.sink());
  std::int64_t next_ping = 30 * kMs;
  std::uint16_t bearing = 3200;
  for (std::int64_t t = 0; t <= 5 * kSecond; t += 100 * kMs) {
    const double s = static_cast<double>(t) * 1e-9;
    p.ingest("tether", rov_fix(t, s, 0.0));
    p.ingest("rov", rov(t, 10.0, 10.0 * s));
    while (next_ping < t) {
      p.ingest("sonar", ping(next_ping, bearing));
      bearing = static_cast<std::uint16_t>(bearing + 32);
      next_ping += 70 * kMs;
    }
  }
  ASSERT_GT(c.rays.size(), 60u);
  for (std::size_t i = 0; i < c.rays.size(); ++i) {
    const mapping::PlacedRay& r = c.rays[i];
    const double s = static_cast<double>(r.time_ns - kUtcEpochNs) * 1e-9;
    EXPECT_NEAR(r.origin.x, s, 1e-6) << i;
    // Ahead of a horizontal head, turned by the ROV's heading and the bearing.
    const double b =
        10.0 * s + 32.0 * static_cast<double>(i) * protocol::seanet::kDegreesPerBearingUnit;
    EXPECT_NEAR(r.direction.x, std::sin(deg_to_rad(b)), 1e-9) << i;
    EXPECT_NEAR(r.direction.y, std::cos(deg_to_rad(b)), 1e-9) << i;
    if (i > 0) {
      EXPECT_GT(r.time_ns, c.rays[i - 1].time_ns);  // in ping order
    }
  }
  EXPECT_EQ(p.rays().waited_out, 0u);
}

TEST(PosePipeline, AFullQueuePlacesTheOldestAtOnceAndFlushPlacesTheRest) {
  PoseConfig config = absolute_config();
  config.max_pending_pings = 3;
  config.hold_tolerance = 0.0;  // pings 10 ms after the telemetry would be placed holding it
  PosePipeline p(config);
  Collector c;
  p.add_ray_sink(c.sink());
  p.ingest("tether", rov_fix(0, 0.0, 0.0));
  p.ingest("rov", rov(0, 10.0, 90.0));
  for (int i = 1; i <= 5; ++i) p.ingest("sonar", ping(i * 10 * kMs, 3200));
  EXPECT_EQ(p.pending(), 3u);
  EXPECT_EQ(c.rays.size(), 2u);
  EXPECT_EQ(p.rays().forced, 2u);
  p.flush();
  EXPECT_EQ(p.pending(), 0u);
  EXPECT_EQ(c.rays.size(), 5u);
  EXPECT_EQ(p.rays().forced, 5u);
  EXPECT_EQ(p.rays().pings, 5u);
}

TEST(PosePipeline, EverySinkSeesEveryRay) {
  PosePipeline p(absolute_config());
  Collector a, b;
  p.add_ray_sink(a.sink());
  p.add_ray_sink(b.sink());
  p.ingest("tether", rov_fix(0, 0.0, 0.0));
  p.ingest("rov", rov(0, 10.0, 90.0));
  p.ingest("sonar", ping(0, 4800));  // the ping's time has been reported: placed at once
  ASSERT_EQ(a.rays.size(), 1u);
  ASSERT_EQ(b.rays.size(), 1u);
  EXPECT_NEAR(a.rays[0].direction.y, -1.0, 1e-12);  // heading east, starboard is south
  EXPECT_EQ(a.rays[0].intensities, b.rays[0].intensities);
}

TEST(PosePipeline, WithoutAHoldToleranceRelativeModeWaitsForTheBoatGps) {
  PoseConfig config;
  config.hold_tolerance = 0.0;
  PosePipeline p(config);
  Collector c;
  p.add_ray_sink(c.sink());
  p.ingest("gps", fix(0, kPipelineLat0, kPipelineLon0, kPipelineGeoid));
  p.ingest("tether", offset(0, 5, 0, 5));
  p.ingest("rov", rov(0, 5.0, 0.0));
  p.ingest("sonar", ping(500 * kMs, 3200));
  p.ingest("tether", offset(kSecond, 5, 0, 5));
  p.ingest("rov", rov(kSecond, 5.0, 0.0));
  EXPECT_EQ(p.pending(), 1u);  // the next boat fix is what it waits for
  p.ingest("gps", hdt(kSecond, 10.0));
  EXPECT_EQ(p.pending(), 1u);  // a heading is not a position
  p.ingest("gps", fix(kSecond, kPipelineLat0, kPipelineLon0, kPipelineGeoid));
  EXPECT_EQ(c.rays.size(), 1u);
  EXPECT_EQ(p.rays().waited_out, 0u);
}

// The rays do not depend on when the caller's clock ticks: a ray whose wait runs out is placed
// with the records received before its deadline, whether a tick or the next record notices it.
// Here the boat GPS falls silent for four seconds while the boat drifts east at 1 m/s; the rays
// of that gap wait for it, the later ones are interpolated across it, the earlier ones wait out
// and hold the last fix. Three callers: ticks every 250 ms at two phases, and none at all.
TEST(PosePipeline, RaysDoNotDependOnWhenTheClockTicks) {
  struct Event {
    std::int64_t t;
    std::string device;
    protocol::Record record;
  };
  std::vector<Event> events;
  for (std::int64_t ms = 0; ms <= 8000; ms += 100) {
    const std::int64_t t = ms * kMs;
    if (ms % 1000 == 0 && (ms <= 1000 || ms >= 6000)) {
      const Geo g = offset_geo(kPipelineLat0, kPipelineLon0, kPipelineGeoid,
                               static_cast<double>(ms) / 1000.0, 0.0);
      events.push_back({t, "gps", fix(t, g.lat, g.lon, kPipelineGeoid)});
    }
    events.push_back({t + 3 * kMs, "tether", offset(t + 3 * kMs, 10, 0, 5)});
    events.push_back({t + 7 * kMs, "rov", rov(t + 7 * kMs, 5.0, 90.0)});
    if (ms >= 1100) {
      events.push_back({t + 50 * kMs, "sonar",
                        ping(t + 50 * kMs, static_cast<std::uint16_t>(3200 + ms % 1600))});
    }
  }
  // The fix that ends the outage, at 5.23 s; and a ping whose wait runs out at 5.22 s, between
  // two records: whether a tick falls in that gap must not matter.
  const Geo back = offset_geo(kPipelineLat0, kPipelineLon0, kPipelineGeoid, 5.23, 0.0);
  events.push_back({5230 * kMs, "gps", fix(5230 * kMs, back.lat, back.lon, kPipelineGeoid)});
  events.push_back({3720 * kMs, "sonar", ping(3720 * kMs, 3333)});
  std::stable_sort(events.begin(), events.end(),
                   [](const Event& a, const Event& b) { return a.t < b.t; });

  const auto run = [&](std::optional<std::int64_t> tick_phase) {
    // Nothing held (hold_tolerance 0): the rays of the outage wait for the GPS, and some wait out.
    PoseConfig config;
    config.hold_tolerance = 0.0;
    PosePipeline p{config};
    Collector c;
    p.add_ray_sink(c.sink());
    std::int64_t next_tick = tick_phase.value_or(0);
    for (const Event& e : events) {
      while (tick_phase && next_tick < e.t) {
        p.advance(next_tick);
        next_tick += 250 * kMs;
      }
      p.ingest(e.device, e.record);
    }
    p.flush();
    return std::make_pair(std::move(c.rays), p.rays());
  };
  const auto [a, a_counts] = run(0);
  const auto [b, b_counts] = run(220 * kMs);
  const auto [c, c_counts] = run(std::nullopt);
  ASSERT_GT(a_counts.waited_out, 5u);  // the rays of the outage's start waited out
  ASSERT_EQ(a.size(), b.size());
  ASSERT_EQ(a.size(), c.size());
  EXPECT_EQ(a_counts.waited_out, b_counts.waited_out);
  EXPECT_EQ(a_counts.waited_out, c_counts.waited_out);
  for (std::size_t i = 0; i < a.size(); ++i) {
    for (const auto* other : {&b, &c}) {
      const mapping::PlacedRay& x = a[i];
      const mapping::PlacedRay& y = (*other)[i];
      ASSERT_EQ(x.time_ns, y.time_ns) << i;
      ASSERT_EQ(x.origin.x, y.origin.x) << "ray " << i << " at " << x.time_ns - kUtcEpochNs;
      ASSERT_EQ(x.origin.y, y.origin.y) << i;
      ASSERT_EQ(x.direction.x, y.direction.x) << i;
      ASSERT_EQ(x.sigma_m, y.sigma_m) << i;
    }
  }
}

TEST(PosePipeline, ABoatFixIsHeldWhenItsDriftCostsLessThanTheTolerance) {
  // The boat drifts 0.2 m/s: the fix 0.5 s before the ping is at most 0.1 m off, against a
  // ray error of metres. The telemetry and the tether are still waited for.
  PosePipeline p(PoseConfig{});
  Collector c;
  p.add_ray_sink(c.sink());
  p.ingest("gps", fix(0, kPipelineLat0, kPipelineLon0, kPipelineGeoid));
  p.ingest("tether", offset(0, 5, 0, 5));
  p.ingest("rov", rov(0, 5.0, 0.0));
  p.ingest("sonar", ping(500 * kMs, 3200));
  p.ingest("tether", offset(kSecond, 5, 0, 5));
  EXPECT_EQ(p.pending(), 1u);  // the ROV's heading may have swung the far end by metres
  p.ingest("rov", rov(kSecond, 5.0, 0.0));
  ASSERT_EQ(c.rays.size(), 1u);
  EXPECT_EQ(p.rays().held[static_cast<std::size_t>(Source::gps)], 1u);
  EXPECT_EQ(p.rays().held[static_cast<std::size_t>(Source::tether)], 0u);
  EXPECT_EQ(p.rays().held[static_cast<std::size_t>(Source::rov)], 0u);
  EXPECT_EQ(p.rays().waited_out, 0u);
  const mapping::DelayFigures waits = p.wait_figures();
  EXPECT_EQ(waits.count, 1u);
  EXPECT_DOUBLE_EQ(waits.max_ms, 500.0);  // placed on the telemetry of t = 1 s
}

TEST(PosePipeline, TheHoldErrorIsTheGrowthRateTimesTheAgeOfTheLatestSample) {
  PoseEstimator e(absolute_config());
  EXPECT_EQ(e.hold_error_m(Source::tether, kSecond, 50.0), kPipelineInf);  // nothing to hold
  e.ingest("tether", rov_fix(0, 0.0, 0.0));
  e.ingest("rov", rov(0, 10.0, 90.0));
  EXPECT_NEAR(e.hold_error_m(Source::tether, 200 * kMs, 50.0), 1.5 * 0.2, 1e-12);
  EXPECT_NEAR(e.hold_error_m(Source::rov, 200 * kMs, 50.0),
              std::hypot(1.0 * 0.2, deg_to_rad(30.0 * 0.2) * 50.0), 1e-12);
  EXPECT_EQ(e.hold_error_m(Source::rov, 0, 50.0), 0.0);  // a sample at the ping's own time
}

TEST(PosePipeline, TheHeldTetherIsCountedAndTheRayLeavesOnTheTelemetry) {
  // Tether fixes every second: a ping 300 ms after a fix holds it (at most 0.45 m at 1.5 m/s,
  // against a ray error of metres) instead of waiting 700 ms; but a heading 300 ms old may
  // have swung the far end of the ping by 8 m, so the telemetry is waited for.
  PosePipeline p(absolute_config());
  Collector c;
  p.add_ray_sink(c.sink());
  p.ingest("tether", rov_fix(0, 0.0, 0.0));
  p.ingest("rov", rov(0, 10.0, 90.0));
  p.ingest("sonar", ping(300 * kMs, 3200));
  EXPECT_EQ(p.pending(), 1u);
  p.ingest("rov", rov(350 * kMs, 10.0, 90.0));
  ASSERT_EQ(c.rays.size(), 1u);
  EXPECT_EQ(p.rays().held[static_cast<std::size_t>(Source::tether)], 1u);
  EXPECT_NEAR(c.rays[0].origin.x, 0.0, 1e-9);  // the held fix
}

TEST(PosePipeline, SonarLatencyMovesThePingBack) {
  PoseConfig config = absolute_config();
  config.latency.sonar_ms = 100.0;
  PosePipeline p(config);
  Collector c;
  p.add_ray_sink(c.sink());
  p.ingest("tether", rov_fix(0, 0.0, 0.0));
  p.ingest("rov", rov(0, 10.0, 90.0));
  p.ingest("tether", rov_fix(kSecond, 10.0, 0.0));
  p.ingest("rov", rov(kSecond, 10.0, 90.0));
  p.ingest("sonar", ping(600 * kMs, 3200));  // pinged at 0.5 s
  ASSERT_EQ(c.rays.size(), 1u);
  EXPECT_NEAR(c.rays[0].origin.x, 5.0, 1e-6);
  EXPECT_EQ(c.rays[0].time_ns, kUtcEpochNs + 600 * kMs);  // the receive time, as recorded
}

TEST(PosePipeline, MemoryStaysBoundedOnALongDive) {
  PosePipeline p(absolute_config());
  std::size_t placed = 0;
  p.add_ray_sink([&](const mapping::PlacedRay&) { ++placed; });
  for (std::int64_t t = 0; t <= 1000 * kSecond; t += 100 * kMs) {
    p.ingest("tether", rov_fix(t, 0.0, 0.0));
    p.ingest("rov", rov(t, 10.0, 90.0));
    p.ingest("sonar", ping(t + 50 * kMs, 3200));
  }
  EXPECT_GT(placed, 9990u);
  for (const ChannelStatus& ch : p.estimator().channels()) {
    EXPECT_LT(ch.samples, 100u) << ch.name;  // seconds of data, not the whole dive
  }
}

// Two frames in one read share its receive time: when the laptop reads late (a loaded machine,
// a replay), both pings are rays, none is lost as a "duplicate".
TEST(PosePipeline, TwoPingsOfOneReadAreBothPlaced) {
  PosePipeline p(absolute_config());
  Collector c;
  p.add_ray_sink(c.sink());
  p.ingest("tether", rov_fix(0, 0.0, 0.0));
  p.ingest("rov", rov(0, 10.0, 90.0));
  EXPECT_EQ(p.ingest("sonar", ping(500 * kMs, 3200)).kind, Kind::accepted);
  EXPECT_EQ(p.ingest("sonar", ping(500 * kMs, 3232)).kind, Kind::accepted);
  p.ingest("tether", rov_fix(kSecond, 1.0, 0.0));
  p.ingest("rov", rov(kSecond, 11.0, 90.0));
  ASSERT_EQ(c.rays.size(), 2u);
  EXPECT_EQ(c.rays[0].origin.x, c.rays[1].origin.x);
  EXPECT_NE(c.rays[0].direction.y, c.rays[1].direction.y);  // two bearings
  EXPECT_EQ(p.sonar_counters().rejected_total(), 0u);
}

// ---- ping rejections: counted, logged, never placed ----

class PingRejections : public ::testing::Test {
 protected:
  void SetUp() override {
    p.add_ray_sink(c.sink());
    p.ingest("tether", rov_fix(0, 0.0, 0.0));
    p.ingest("rov", rov(0, 10.0, 90.0));
    ASSERT_EQ(p.ingest("sonar", ping(kSecond, 3200)).kind, Kind::accepted);
  }
  void expect_rejected(const protocol::SonarPing& bad, Rejection why) {
    const std::uint64_t n = p.sonar_counters().rejected[static_cast<std::size_t>(why)];
    const IngestOutcome o = p.ingest("sonar", bad);
    EXPECT_EQ(o.kind, Kind::rejected);
    EXPECT_EQ(o.reason, why) << o.detail;
    EXPECT_FALSE(o.detail.empty());
    EXPECT_EQ(p.sonar_counters().rejected[static_cast<std::size_t>(why)], n + 1);
    EXPECT_EQ(p.rays().pings, 1u);
  }
  PosePipeline p{absolute_config()};
  Collector c;
};

TEST_F(PingRejections, EachIsCountedAndNoneIsPlaced) {
  const std::int64_t t = 2 * kSecond;
  expect_rejected(ping(kSecond - 1, 3200), Rejection::out_of_order);
  expect_rejected(ping(-1, 3200), Rejection::bad_time);
  expect_rejected(ping(t, 6400), Rejection::out_of_range);
  auto with = [&](auto change) {
    protocol::SonarPing g = ping(t, 3200);
    change(g);
    return g;
  };
  expect_rejected(with([](auto& g) { g.head_status = protocol::SonarPing::kStatusMotErr; }),
                  Rejection::head_fault);
  expect_rejected(with([](auto& g) { g.bin_length_m = std::nan(""); }), Rejection::not_finite);
  expect_rejected(with([](auto& g) { g.bin_length_m = 0.0; }), Rejection::out_of_range);
  expect_rejected(with([](auto& g) { g.bin_length_m = 20.0; }), Rejection::out_of_range);
  expect_rejected(with([](auto& g) { g.intensities.clear(); }), Rejection::out_of_range);
  expect_rejected(with([](auto& g) { g.mounting.offset_down_m = kPipelineInf; }),
                  Rejection::not_finite);
  expect_rejected(with([](auto& g) { g.mounting.bearing_offset_deg = std::nan(""); }),
                  Rejection::not_finite);
  expect_rejected(with([](auto& g) { g.mounting.offset_forward_m = 50.0; }),
                  Rejection::out_of_range);
  expect_rejected(with([](auto& g) { g.mounting.bearing_offset_deg = 400.0; }),
                  Rejection::out_of_range);
  expect_rejected(
      with([](auto& g) { g.mounting.orientation = static_cast<protocol::SonarOrientation>(7); }),
      Rejection::out_of_range);
  p.flush();
  EXPECT_EQ(c.rays.size(), 1u);  // only the good one
  EXPECT_EQ(p.sonar_counters().accepted, 1u);
  // Other SeaNet records from the sonar are not pings: ignored.
  EXPECT_EQ(p.ingest("sonar", protocol::SonarAlive{}).kind, Kind::ignored);
  EXPECT_EQ(p.sonar_counters().ignored, 1u);
}
