// The VideoRay drivers against the simulated ROVs on pseudo-terminals, through a real
// DeviceSession: the published telemetry matches the simulated truth within its quantisation,
// every mode survives garbage, dropouts and link loss, and, above all, no mode ever writes to
// the vehicle: each simulator records any write as a violation, and every test fails on one.

#include <fcntl.h>
#include <unistd.h>

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include <nlohmann/json.hpp>

#include "cavemap/drivers/device_config.hpp"
#include "cavemap/drivers/device_session.hpp"
#include "cavemap/protocol/videoray/pro3.hpp"
#include "cavemap/protocol/videoray/pro4.hpp"
#include "cavemap/sim/rov/videoray_pro3_sim.hpp"
#include "cavemap/sim/rov/videoray_pro4_sim.hpp"
#include "test_support.hpp"

using namespace cavemap;
using namespace std::chrono_literals;
using protocol::DeviceState;
using protocol::RovTelemetry;
namespace vr = cavemap::protocol::videoray;
namespace p4 = cavemap::protocol::videoray::pro4;

namespace {

struct TxRecorder final : drivers::RawSink {
  protocol::ByteVector tx;
  void on_raw(std::string_view, drivers::Direction d, protocol::RxTime,
              protocol::Bytes b) override {
    if (d == drivers::Direction::tx) tx.insert(tx.end(), b.begin(), b.end());
  }
};

double heading_error(double a, double b) {
  return std::fabs(vr::angle_difference(a, b));
}

// The emission a record answers: the latest one sent before the record was received.
const sim::rov::Emitted* emission_before(const std::vector<sim::rov::Emitted>& emitted,
                                         std::int64_t rx_ns) {
  const sim::rov::Emitted* best = nullptr;
  for (const auto& e : emitted) {
    if (e.steady_ns > rx_ns) break;
    best = &e;
  }
  return best;
}

struct RovPty : testing::Test {
  boost::asio::io_context io;
  test::TempDir dir;
  drivers::Bus bus;
  TxRecorder raw;
  drivers::Environment environment;
  std::vector<RovTelemetry> telemetry;
  std::unique_ptr<sim::rov::VideoRayPro3Sim> pro3;
  std::unique_ptr<sim::rov::VideoRayPro4Sim> pro4;
  std::unique_ptr<drivers::DeviceSession> session;

  void SetUp() override {
    bus.subscribe([this](std::string_view device, const protocol::Record& r) {
      EXPECT_EQ(device, "rov");
      if (const auto* t = std::get_if<RovTelemetry>(&r)) telemetry.push_back(*t);
    });
  }

  void TearDown() override {
    // The safety proof, for every test and every mode: nothing was written to the vehicle
    // that a simulator would have executed.
    if (pro3) {
      EXPECT_TRUE(pro3->violations().empty()) << pro3->violations().front();
      EXPECT_TRUE(raw.tx.empty()) << "a Pro III driver sent " << protocol::hex_dump(raw.tx);
    }
    if (pro4) {
      EXPECT_TRUE(pro4->violations().empty()) << pro4->violations().front();
    }
    if (session) {
      EXPECT_EQ(session->status().writes_refused, 0u);
    }
    session.reset();
  }

  sim::PtyEndpoint::Options pty(unsigned baud) { return {dir / "rov", baud, 1 << 16}; }

  void make_pro3(sim::rov::VideoRayPro3Sim::Options o,
                 sim::rov::Trajectory t = sim::rov::default_dive()) {
    o.pty = pty(9600);
    auto s = sim::rov::VideoRayPro3Sim::create(io, std::move(o), std::move(t));
    ASSERT_TRUE(s) << s.error().message();
    pro3 = std::move(*s);
  }

  void make_pro4(sim::rov::VideoRayPro4Sim::Options o,
                 sim::rov::Trajectory t = sim::rov::default_dive()) {
    o.pty = pty(115200);
    auto s = sim::rov::VideoRayPro4Sim::create(io, std::move(o), std::move(t));
    ASSERT_TRUE(s) << s.error().message();
    pro4 = std::move(*s);
  }

  // The device as cavemapd would configure it from devices.rov.
  void start_session(const char* driver, nlohmann::json keys = nlohmann::json::object()) {
    keys["driver"] = driver;
    keys["path"] = (dir / "rov").string();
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
  bool wait_records(std::size_t n, std::chrono::milliseconds timeout = 10s) {
    return test::run_until(
        io, [&] { return telemetry.size() >= n; }, timeout);
  }
  std::uint64_t counter(const std::string& name) {
    const auto s = session->status();
    auto it = s.driver_counters.find(name);
    return it == s.driver_counters.end() ? 0 : it->second;
  }
};

// Pro III --------------------------------------------------------------------------------------

TEST_F(RovPty, Pro3PassiveTelemetryMatchesTheTruthWithinItsQuantisation) {
  sim::rov::VideoRayPro3Sim::Options o;
  make_pro3(o);
  environment.magnetic_variation_deg = -3.5;  // the boat GPS's, as the daemon keeps it
  start_session("videoray-pro3");
  pro3->start();
  ASSERT_TRUE(wait_records(40)) << telemetry.size();
  EXPECT_EQ(session->state(), DeviceState::streaming);

  const vr::Pro3Options cal;
  const double depth_step = vr::pro3::depth_m_from_raw(1, cal) - vr::pro3::depth_m_from_raw(0, cal);
  EXPECT_NEAR(depth_step, 0.1, 0.001);  // the thesis's 0.1 m steps
  const auto& emitted = pro3->emitted();
  ASSERT_LE(telemetry.size(), emitted.size());
  for (std::size_t i = 0; i < telemetry.size(); ++i) {
    const RovTelemetry& t = telemetry[i];
    const sim::rov::RovTruth& truth = emitted[i].truth;
    EXPECT_EQ(t.source, "pro3");
    EXPECT_LE(heading_error(*t.heading_mag_deg, truth.heading_deg), 0.5 + 1e-9) << i;
    EXPECT_LE(std::fabs(*t.depth_m - truth.depth_m), depth_step / 2 + 1e-9) << i;
    EXPECT_DOUBLE_EQ(*t.declination_deg, -3.5);
    EXPECT_LE(heading_error(*t.heading_true_deg, truth.heading_deg - 3.5), 0.5 + 1e-9) << i;
    EXPECT_GE(t.time.steady_ns, emitted[i].steady_ns);
  }
  const auto st = session->status();
  EXPECT_EQ(st.bytes_out, 0u);
  EXPECT_EQ(st.decode_errors, 0u);
  EXPECT_EQ(st.skipped_bytes, 0u);
}

TEST_F(RovPty, Pro3ConfiguredDeclinationWinsOverTheGps) {
  make_pro3({});
  environment.magnetic_variation_deg = 20.5;
  start_session("videoray-pro3", {{"declination_deg", -1.0}});
  pro3->start();
  ASSERT_TRUE(wait_records(5));
  for (const auto& t : telemetry) {
    EXPECT_DOUBLE_EQ(*t.declination_deg, -1.0);
    EXPECT_NEAR(vr::angle_difference(*t.heading_mag_deg, *t.heading_true_deg), -1.0, 1e-9);
  }
}

TEST_F(RovPty, Pro3MergedTapFramesBothDirections) {
  sim::rov::VideoRayPro3Sim::Options o;
  o.merged_tap = true;  // every fourth control packet spells `28 31 02` inside
  make_pro3(o);
  start_session("videoray-pro3");
  pro3->start();
  ASSERT_TRUE(wait_records(30));
  const auto& emitted = pro3->emitted();
  const vr::Pro3Options cal;
  const double half_step =
      (vr::pro3::depth_m_from_raw(1, cal) - vr::pro3::depth_m_from_raw(0, cal)) / 2;
  for (std::size_t i = 0; i < telemetry.size(); ++i) {
    EXPECT_LE(heading_error(*telemetry[i].heading_mag_deg, emitted[i].truth.heading_deg),
              0.5 + 1e-9);
    EXPECT_LE(std::fabs(*telemetry[i].depth_m - emitted[i].truth.depth_m), half_step + 1e-9);
  }
  const auto st = session->status();
  EXPECT_EQ(st.bad_frames, 0u);
  EXPECT_EQ(st.decode_errors, 0u);
  EXPECT_EQ(st.skipped_bytes, 0u);
  EXPECT_GE(counter("control_packets"), 30u);
  EXPECT_EQ(counter("unanswered_controls"), 0u);
}

TEST_F(RovPty, Pro3SurvivesGarbageDropoutsAndCorruptedBytes) {
  sim::rov::VideoRayPro3Sim::Options o;
  o.reply_hz = 40;
  o.faults = {0.1, 0.1, 0.1, 42};  // dropouts, corrupted bytes, garbage between replies
  make_pro3(o);
  start_session("videoray-pro3");
  pro3->start();
  ASSERT_TRUE(wait_records(150, 20s)) << telemetry.size();
  ASSERT_GT(pro3->faults().corrupted(), 0u);
  ASSERT_GT(pro3->faults().garbage_bursts(), 0u);
  ASSERT_GT(pro3->faults().dropped(), 0u);

  const vr::Pro3Options cal;
  const double half_step =
      (vr::pro3::depth_m_from_raw(1, cal) - vr::pro3::depth_m_from_raw(0, cal)) / 2;
  std::size_t exact = 0;
  for (const auto& t : telemetry) {
    const auto* e = emission_before(pro3->emitted(), t.time.steady_ns);
    ASSERT_NE(e, nullptr);
    const double dh = heading_error(*t.heading_mag_deg, e->truth.heading_deg);
    const double dd = std::fabs(*t.depth_m - e->truth.depth_m);
    if (dh <= 0.5 + 1e-9 && dd <= half_step + 1e-9) ++exact;
    // No checksum exists, so a corrupted reply can pass the range checks; the plausibility
    // check still bounds how far off anything published can be.
    EXPECT_LE(dh, cal.max_heading_step_deg + 1.0);
    EXPECT_LE(dd, cal.max_depth_step_m + 0.2);
  }
  EXPECT_GE(static_cast<double>(exact), 0.97 * static_cast<double>(telemetry.size()));
  const auto st = session->status();
  EXPECT_GT(st.skipped_bytes, 0u);
  EXPECT_GT(st.bad_frames + st.decode_errors, 0u);
  EXPECT_EQ(st.bytes_out, 0u);
}

TEST_F(RovPty, Pro3LinkLossAndReturn) {
  make_pro3({});
  start_session("videoray-pro3", {{"silence_ms", 300}});
  pro3->start();
  ASSERT_TRUE(wait_records(5));
  // The ROV stops answering (tether fault): the port stays, the device goes silent.
  pro3->set_answering(false);
  ASSERT_TRUE(wait_state(DeviceState::silent));
  pro3->set_answering(true);
  ASSERT_TRUE(wait_state(DeviceState::streaming));
  // The cable is pulled, then plugged back in.
  pro3->endpoint().hangup();
  ASSERT_TRUE(wait_state(DeviceState::absent));
  const std::size_t before = telemetry.size();
  ASSERT_FALSE(pro3->endpoint().reappear());
  ASSERT_TRUE(wait_state(DeviceState::streaming));
  ASSERT_TRUE(wait_records(before + 5));
  EXPECT_EQ(session->status().reconnects, 1u);
  const auto* e = emission_before(pro3->emitted(), telemetry.back().time.steady_ns);
  ASSERT_NE(e, nullptr);
  EXPECT_LE(heading_error(*telemetry.back().heading_mag_deg, e->truth.heading_deg), 0.5 + 1e-9);
}

// Pro 4 ----------------------------------------------------------------------------------------

struct Tolerance {
  double heading_deg = 0.05;  // degrees × 10, rounded
  double depth_m = 0.5 * 100.0 / (vr::kSeaWaterDensity * vr::kStandardGravity);  // 0.5 mbar
  double temp_c = 0.005;
};

void expect_pro4_matches(const RovTelemetry& t, const sim::rov::RovTruth& truth,
                         const Tolerance& tol, std::size_t i) {
  EXPECT_EQ(t.source, "pro4");
  if (t.heading_mag_deg) {
    EXPECT_LE(heading_error(*t.heading_mag_deg, truth.heading_deg), tol.heading_deg + 1e-9) << i;
    EXPECT_LE(std::fabs(*t.pitch_deg - truth.pitch_deg), tol.heading_deg + 1e-9) << i;
    EXPECT_LE(std::fabs(*t.roll_deg - truth.roll_deg), tol.heading_deg + 1e-9) << i;
    EXPECT_LE(std::fabs(*t.depth_m - truth.depth_m), tol.depth_m + 1e-9) << i;
  }
  if (t.water_temp_c) {
    EXPECT_LE(std::fabs(*t.water_temp_c - truth.water_temp_c), tol.temp_c + 1e-9) << i;
  }
}

// Every byte the driver sent, framed with the production framer: all reads of node 1.
void expect_only_reads(const protocol::ByteVector& tx) {
  auto framer = p4::make_framer();
  struct Check final : protocol::FrameSink {
    std::size_t frames = 0;
    void on_frame(const protocol::Frame& f) override {
      ++frames;
      EXPECT_TRUE(p4::is_csr_read(f.bytes, 1)) << protocol::hex_dump(f.bytes);
      EXPECT_EQ(f.bytes[5], 0);
    }
  } check;
  framer->feed(tx, {}, check);
  framer->finish();
  EXPECT_GT(check.frames, 0u);
  EXPECT_EQ(framer->stats().skipped_bytes, 0u);
  EXPECT_EQ(check.frames * 8, tx.size());
}

TEST_F(RovPty, Pro4PollingMatchesTheTruthWithinItsQuantisation) {
  make_pro4({});
  start_session("videoray-pro4", {{"poll_interval_ms", 50}, {"temperature_interval_ms", 400}});
  pro4->start();
  const auto started = std::chrono::steady_clock::now();
  ASSERT_TRUE(test::run_until(
      io,
      [&] {
        return std::count_if(telemetry.begin(), telemetry.end(),
                             [](const auto& t) { return t.water_temp_c.has_value(); }) >= 2 &&
               telemetry.size() >= 30;
      },
      15s));
  const double elapsed =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
  EXPECT_EQ(session->state(), DeviceState::streaming);
  const auto& emitted = pro4->emitted();
  ASSERT_LE(telemetry.size(), emitted.size());
  for (std::size_t i = 0; i < telemetry.size(); ++i) {
    expect_pro4_matches(telemetry[i], emitted[i].truth, {}, i);
  }
  // Read-only: every frame sent is a zero-length CSR read the simulator accepted.
  expect_only_reads(raw.tx);
  EXPECT_EQ(pro4->reads() * 8, raw.tx.size());
  // Never faster than configured: attitude polls at most one per 50 ms (plus the first).
  EXPECT_LE(static_cast<double>(counter("attitude_polls")), elapsed / 0.050 + 2.0);
  EXPECT_GE(counter("temperature_polls"), 2u);
  EXPECT_EQ(session->status().decode_errors, 0u);
}

TEST_F(RovPty, Pro4RetriesTimeoutsAndSilence) {
  sim::rov::VideoRayPro4Sim::Options o;
  o.faults = {0.3, 0.0, 0.0, 7};  // 30 % of requests go unanswered
  make_pro4(o);
  start_session(
      "videoray-pro4",
      {{"poll_interval_ms", 40}, {"reply_timeout_ms", 40}, {"retries", 2}, {"silence_ms", 400}});
  pro4->start();
  ASSERT_TRUE(wait_records(30, 20s));
  EXPECT_GT(counter("retries"), 0u);
  for (const auto& t : telemetry) {
    const auto* e = emission_before(pro4->emitted(), t.time.steady_ns);
    ASSERT_NE(e, nullptr);
    expect_pro4_matches(t, e->truth, {}, 0);
  }
  // The ROV stops answering: every poll times out, is retried, given up; the device is silent.
  pro4->set_answering(false);
  ASSERT_TRUE(wait_state(DeviceState::silent));
  const std::uint64_t given_up = counter("attitude_timeouts");
  EXPECT_GT(given_up, 0u);
  pro4->set_answering(true);
  ASSERT_TRUE(wait_state(DeviceState::streaming));
  expect_only_reads(raw.tx);
}

TEST_F(RovPty, Pro4EchoGarbageAndCorruptionNeverReachTheTelemetry) {
  sim::rov::VideoRayPro4Sim::Options o;
  o.echo_requests = true;            // the RS-485 adapter hands the host its own requests
  o.faults = {0.0, 0.2, 0.2, 1234};  // corrupted bytes, garbage before replies
  make_pro4(o);
  start_session("videoray-pro4", {{"poll_interval_ms", 20}, {"reply_timeout_ms", 50}});
  pro4->start();
  ASSERT_TRUE(wait_records(60, 20s));
  ASSERT_GT(pro4->faults().corrupted(), 0u);
  // Both XOR checksums catch every corrupted byte: everything published is exact.
  for (const auto& t : telemetry) {
    const auto* e = emission_before(pro4->emitted(), t.time.steady_ns);
    ASSERT_NE(e, nullptr);
    expect_pro4_matches(t, e->truth, {}, 0);
  }
  const auto st = session->status();
  EXPECT_GT(st.bad_frames + st.skipped_bytes, 0u);
  EXPECT_GT(counter("requests_seen"), 0u);  // the echo, recognised and ignored
  EXPECT_EQ(counter("writes_seen"), 0u);
  expect_only_reads(raw.tx);
}

TEST_F(RovPty, Pro4SensorNoiseIsWhatTheSimulatorWasAskedFor) {
  sim::rov::VideoRayPro4Sim::Options o;
  o.noise = {0.02, 0.3, 0.2, 0.01};  // depth m, heading °, pitch/roll °, water °C (1 sigma)
  o.faults.seed = 5;
  make_pro4(o);
  start_session("videoray-pro4", {{"poll_interval_ms", 20}, {"temperature_interval_ms", 0}});
  pro4->start();
  ASSERT_TRUE(wait_records(200, 20s));
  const Tolerance quantisation;
  double heading_sq = 0.0, depth_sq = 0.0;
  for (std::size_t i = 0; i < telemetry.size(); ++i) {
    const sim::rov::RovTruth& truth = pro4->emitted()[i].truth;
    const double dh = vr::angle_difference(truth.heading_deg, *telemetry[i].heading_mag_deg);
    const double dd = *telemetry[i].depth_m - truth.depth_m;
    // Five sigma plus the quantisation: never off by more.
    EXPECT_LE(std::fabs(dh), 5 * 0.3 + quantisation.heading_deg) << i;
    EXPECT_LE(std::fabs(dd), 5 * 0.02 + quantisation.depth_m) << i;
    heading_sq += dh * dh;
    depth_sq += dd * dd;
  }
  // And the spread is the one asked for (200 samples: within about ±25 % of sigma).
  const double n = static_cast<double>(telemetry.size());
  EXPECT_NEAR(std::sqrt(heading_sq / n), 0.3, 0.08);
  EXPECT_NEAR(std::sqrt(depth_sq / n), 0.02, 0.006);
}

TEST_F(RovPty, Pro4FirmwareInWholeDegrees) {
  sim::rov::VideoRayPro4Sim::Options o;
  o.attitude_scale = vr::AngleScale::degrees;
  make_pro4(o);
  start_session("videoray-pro4", {{"heading_scale", "deg"}, {"poll_interval_ms", 30}});
  pro4->start();
  ASSERT_TRUE(wait_records(15));
  Tolerance tol;
  tol.heading_deg = 0.5;
  for (std::size_t i = 0; i < telemetry.size(); ++i) {
    expect_pro4_matches(telemetry[i], pro4->emitted()[i].truth, tol, i);
  }
}

TEST_F(RovPty, Pro4ListenModeDecodesCockpitsTrafficAndNeverSends) {
  sim::rov::VideoRayPro4Sim::Options o;
  o.cockpit_hz = 25;  // Cockpit is the bus master; the tap sees its writes and the replies
  make_pro4(o);
  start_session("videoray-pro4", {{"mode", "listen"}});
  pro4->start();
  ASSERT_TRUE(wait_records(20));
  for (std::size_t i = 0; i < telemetry.size(); ++i) {
    expect_pro4_matches(telemetry[i], pro4->emitted()[i].truth, {}, i);
  }
  EXPECT_GE(counter("writes_seen"), 20u);  // Cockpit's, seen and not decoded as telemetry
  EXPECT_TRUE(raw.tx.empty());
  EXPECT_EQ(session->status().bytes_out, 0u);
  EXPECT_EQ(pro4->reads(), 0u);
}

TEST_F(RovPty, Pro4LinkLossAndReturn) {
  make_pro4({});
  start_session("videoray-pro4", {{"poll_interval_ms", 30}});
  pro4->start();
  ASSERT_TRUE(wait_records(5));
  pro4->endpoint().hangup();
  ASSERT_TRUE(wait_state(DeviceState::absent));
  const std::size_t before = telemetry.size();
  ASSERT_FALSE(pro4->endpoint().reappear());
  // Polling starts again on the new connection by itself.
  ASSERT_TRUE(wait_records(before + 5));
  EXPECT_EQ(session->state(), DeviceState::streaming);
  EXPECT_EQ(session->status().reconnects, 1u);
  expect_only_reads(raw.tx);
}

TEST_F(RovPty, Pro4GpsVariationGivesTheTrueHeading) {
  make_pro4({});
  environment.magnetic_variation_deg = 20.5;
  start_session("videoray-pro4", {{"poll_interval_ms", 30}, {"temperature_interval_ms", 0}});
  pro4->start();
  ASSERT_TRUE(wait_records(5));
  for (const auto& t : telemetry) {
    EXPECT_DOUBLE_EQ(*t.declination_deg, 20.5);
    EXPECT_NEAR(vr::angle_difference(*t.heading_mag_deg, *t.heading_true_deg), 20.5, 1e-9);
  }
  EXPECT_EQ(counter("temperature_polls"), 0u);
}

// The simulators' safety check itself: it must catch a write, or the proof above proves nothing.

int open_host_side(const std::string& path) {
  return ::open(path.c_str(), O_RDWR | O_NOCTTY | O_NONBLOCK | O_CLOEXEC);
}

TEST_F(RovPty, SimulatorsRecordEveryWrite) {
  {
    make_pro4({});
    pro4->start();
    const int fd = open_host_side(pro4->path());
    ASSERT_GE(fd, 0);
    const auto write_all = [&](const protocol::ByteVector& b) {
      ASSERT_EQ(::write(fd, b.data(), b.size()), static_cast<ssize_t>(b.size()));
    };
    write_all(protocol::parse_hex("FA AF 01 02 00 07 51 00 00 00 00 00 00 00 00"));  // Cockpit's
    const auto request = [](std::uint8_t node, std::uint8_t flags, std::uint8_t addr) {
      protocol::ByteVector b{0xFA, 0xAF, node, flags, addr, 0x00};
      b.push_back(p4::xor_of(b));
      b.push_back(0x00);
      return b;
    };
    write_all(request(0x01, 0x82, 0xFE));          // a "read" of the reboot register
    write_all(request(0xFF, 0x88, 0x66));          // a broadcast read
    write_all(p4::csr_read(1, 0x66, 8)->bytes());  // fine
    ASSERT_TRUE(test::run_until(
        io, [&] { return pro4->violations().size() >= 3 && pro4->reads() == 1; }, 3s))
        << pro4->violations().size();
    EXPECT_NE(pro4->violations()[0].find("a write: LENGTH 7"), std::string::npos)
        << pro4->violations()[0];
    EXPECT_NE(pro4->violations()[1].find("forbidden register 0xFE"), std::string::npos)
        << pro4->violations()[1];
    EXPECT_NE(pro4->violations()[2].find("single node"), std::string::npos)
        << pro4->violations()[2];
    ::close(fd);
    pro4.reset();  // checked here, not in TearDown
  }
  {
    make_pro3({});
    const int fd = open_host_side(pro3->path());
    ASSERT_GE(fd, 0);
    const auto idle = protocol::parse_hex("23 31 00 00 00 00 00 00");  // the "neutral" packet
    ASSERT_EQ(::write(fd, idle.data(), idle.size()), 8);
    ASSERT_TRUE(test::run_until(
        io, [&] { return !pro3->violations().empty(); }, 3s));
    EXPECT_NE(pro3->violations()[0].find("control packet"), std::string::npos)
        << pro3->violations()[0];
    ::close(fd);
    pro3.reset();
  }
}

}  // namespace
