// videoray-cockpit against a simulated Cockpit Data Export port: the published telemetry
// matches the simulated truth within the export's one decimal, the variation in $VRHDG and the
// declinations are applied as docs/rov.md says, garbage and link loss are survived, and the
// driver never writes a byte (the simulator records any as a violation).

#include <gtest/gtest.h>

#include <cmath>

#include <nlohmann/json.hpp>

#include "cavemap/drivers/device_config.hpp"
#include "cavemap/drivers/device_session.hpp"
#include "cavemap/protocol/videoray/units.hpp"
#include "cavemap/sim/rov/videoray_cockpit_sim.hpp"
#include "test_support.hpp"

using namespace cavemap;
using namespace std::chrono_literals;
using protocol::DeviceState;
using protocol::RovTelemetry;
namespace vr = cavemap::protocol::videoray;

namespace {

constexpr double kOneDecimal = 0.05 + 1e-9;

struct CockpitPty : testing::Test {
  boost::asio::io_context io;
  test::TempDir dir;
  drivers::Bus bus;
  drivers::NullRawSink raw;
  drivers::Environment environment;
  std::vector<RovTelemetry> telemetry;
  std::unique_ptr<sim::rov::VideoRayCockpitSim> cockpit;
  std::unique_ptr<drivers::DeviceSession> session;

  void SetUp() override {
    bus.subscribe([this](std::string_view, const protocol::Record& r) {
      if (const auto* t = std::get_if<RovTelemetry>(&r)) telemetry.push_back(*t);
    });
  }
  void TearDown() override {
    if (cockpit) {
      EXPECT_TRUE(cockpit->violations().empty()) << cockpit->violations().front();
    }
    if (session) {
      EXPECT_EQ(session->status().bytes_out, 0u);
      EXPECT_EQ(session->status().writes_refused, 0u);
    }
    session.reset();
  }

  // 38400 baud: four sentences (about 130 bytes) a cycle at up to 20 Hz fit the line. (At
  // 4800 they would not: Cockpit's "Maximum Rate" has to suit its baud rate.)
  static constexpr unsigned kBaud = 38400;

  void make_cockpit(sim::rov::VideoRayCockpitSim::Options o) {
    o.pty = {dir / "rov", kBaud, 1 << 16};
    auto s = sim::rov::VideoRayCockpitSim::create(io, std::move(o), sim::rov::default_dive());
    ASSERT_TRUE(s) << s.error().message();
    cockpit = std::move(*s);
  }
  void start_session(nlohmann::json keys = nlohmann::json::object()) {
    keys["driver"] = "videoray-cockpit";
    keys["path"] = (dir / "rov").string();
    keys["baud"] = kBaud;
    protocol::ConfigNode node(keys, "devices.rov");
    drivers::DeviceConfig c = drivers::parse_device_config(node, "rov", "raw");
    session = std::make_unique<drivers::DeviceSession>(
        io, "rov", c.describe_link(), c.transport_factory(), c.make_driver(), raw, bus,
        drivers::ReopenBackoff{50ms, 300ms}, &environment);
    session->start();
    ASSERT_TRUE(wait_state(DeviceState::opening));
  }
  bool wait_state(DeviceState s, std::chrono::milliseconds timeout = 3s) {
    return test::run_until(
        io, [&] { return session->state() == s; }, timeout);
  }
  bool wait_records(std::size_t n, std::chrono::milliseconds timeout = 15s) {
    return test::run_until(
        io, [&] { return telemetry.size() >= n; }, timeout);
  }
  const sim::rov::Emitted& truth_for(const RovTelemetry& t) {
    const sim::rov::Emitted* best = nullptr;
    for (const auto& e : cockpit->emitted()) {
      if (e.steady_ns > t.time.steady_ns) break;
      best = &e;
    }
    EXPECT_NE(best, nullptr);
    return *best;
  }
  void expect_matches(const RovTelemetry& t) {
    const sim::rov::RovTruth& truth = truth_for(t).truth;
    EXPECT_EQ(t.source, "cockpit");
    if (t.depth_m) {
      EXPECT_LE(std::fabs(*t.depth_m - truth.depth_m), kOneDecimal);
    }
    if (t.heading_mag_deg) {
      EXPECT_LE(std::fabs(vr::angle_difference(*t.heading_mag_deg, truth.heading_deg)),
                kOneDecimal);
    }
    if (t.pitch_deg) {
      EXPECT_LE(std::fabs(*t.pitch_deg - truth.pitch_deg), kOneDecimal);
    }
    if (t.roll_deg) {
      EXPECT_LE(std::fabs(*t.roll_deg - truth.roll_deg), kOneDecimal);
    }
    if (t.water_temp_c) {
      EXPECT_LE(std::fabs(*t.water_temp_c - truth.water_temp_c), kOneDecimal);
    }
  }
};

}  // namespace

TEST_F(CockpitPty, TelemetryMatchesTheTruthWithinOneDecimal) {
  sim::rov::VideoRayCockpitSim::Options o;
  o.rate_hz = 10;
  make_cockpit(o);
  environment.magnetic_variation_deg = 20.5;
  start_session();
  cockpit->start();
  ASSERT_TRUE(wait_records(40));
  int depth = 0, heading = 0, temp = 0, attitude = 0;
  for (const auto& t : telemetry) {
    expect_matches(t);
    depth += t.depth_m && !t.heading_mag_deg;
    heading += t.heading_mag_deg && !t.depth_m;
    temp += t.water_temp_c.has_value();
    attitude += t.pitch_deg.has_value();
    if (t.heading_mag_deg) {
      EXPECT_DOUBLE_EQ(*t.declination_deg, 20.5);  // no variation in $VRHDG: the GPS's
      EXPECT_NEAR(vr::angle_difference(*t.heading_mag_deg, *t.heading_true_deg), 20.5, 1e-9);
    }
  }
  EXPECT_GT(depth, 5);
  EXPECT_GT(heading, 5);
  EXPECT_GT(temp, 5);
  EXPECT_GT(attitude, 5);
  EXPECT_EQ(session->state(), DeviceState::streaming);
  EXPECT_EQ(session->status().decode_errors, 0u);
}

TEST_F(CockpitPty, HdgVariationIsKeptAndConfiguredDeclinationCoversTheRest) {
  sim::rov::VideoRayCockpitSim::Options o;
  o.variation_deg = -3.0;
  o.depth = o.water_temp = false;
  make_cockpit(o);
  environment.magnetic_variation_deg = 20.5;  // both beaten by what is closer to the data
  start_session({{"declination_deg", 1.0}});
  cockpit->start();
  ASSERT_TRUE(wait_records(10));
  for (const auto& t : telemetry) {
    expect_matches(t);
    ASSERT_TRUE(t.heading_true_deg);
    // $VRHDG (no depth) carries Cockpit's variation; $PVRND (depth too) gets the configured one.
    const double expected = t.depth_m ? 1.0 : -3.0;
    EXPECT_NEAR(*t.declination_deg, expected, 1e-9);
    EXPECT_NEAR(vr::angle_difference(*t.heading_mag_deg, *t.heading_true_deg), expected, 1e-9);
  }
}

TEST_F(CockpitPty, JoinedPitchRollGarbageAndCorruptionNeverReachTheTelemetry) {
  sim::rov::VideoRayCockpitSim::Options o;
  o.rate_hz = 20;
  o.joined_pitch_roll = true;  // "p.p.r.r", as the documentation prints it
  o.faults = {0.1, 0.15, 0.15, 99};
  make_cockpit(o);
  start_session();
  cockpit->start();
  ASSERT_TRUE(wait_records(60, 20s));
  ASSERT_GT(cockpit->faults().corrupted(), 0u);
  for (const auto& t : telemetry) expect_matches(t);  // the checksum catches every corruption
  const auto st = session->status();
  EXPECT_GT(st.bad_frames + st.skipped_bytes, 0u);
}

TEST_F(CockpitPty, LinkLossAndReturn) {
  make_cockpit({});
  start_session({{"silence_ms", 400}});
  cockpit->start();
  ASSERT_TRUE(wait_records(5));
  cockpit->stop();  // Cockpit closed: the port stays, the data stops
  ASSERT_TRUE(wait_state(DeviceState::silent));
  cockpit->start();
  ASSERT_TRUE(wait_state(DeviceState::streaming));
  cockpit->endpoint().hangup();
  ASSERT_TRUE(wait_state(DeviceState::absent));
  const std::size_t before = telemetry.size();
  ASSERT_FALSE(cockpit->endpoint().reappear());
  ASSERT_TRUE(wait_records(before + 5));
  EXPECT_EQ(session->status().reconnects, 1u);
}
