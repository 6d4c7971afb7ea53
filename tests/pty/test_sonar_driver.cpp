// The real DeviceSession and SeanetDriver against the simulated SeaNet head on a pseudo-terminal:
// the full handshake and data loop in every mode of the head, and every fault it can inject.
// Most tests run the head and the driver on shortened timings (the same code paths, seconds
// instead of tens of seconds); one runs both on the timings of docs/protocols/seanet.md §3 at
// 115200 baud.

#include <gtest/gtest.h>

#include <algorithm>
#include <numbers>
#include <thread>

#include "cavemap/drivers/clock.hpp"
#include "cavemap/drivers/device_config.hpp"
#include "cavemap/drivers/device_session.hpp"
#include "cavemap/drivers/serial_transport.hpp"
#include "cavemap/drivers/sonar/seanet_driver.hpp"
#include "cavemap/protocol/seanet/commands.hpp"
#include "cavemap/protocol/seanet/head_params.hpp"
#include "cavemap/protocol/seanet/message.hpp"
#include "cavemap/sim/seanet_head.hpp"
#include "pool_scene.hpp"
#include "test_support.hpp"

using namespace cavemap;
using namespace std::chrono_literals;
namespace seanet = protocol::seanet;
using drivers::sonar::SeanetDriver;
using drivers::sonar::SeanetOptions;
using drivers::sonar::SeanetPhase;
using protocol::DeviceState;

namespace {

struct CountingSink final : drivers::RawSink {
  std::uint64_t rx = 0, tx = 0;
  void on_raw(std::string_view, drivers::Direction d, protocol::RxTime,
              protocol::Bytes b) override {
    (d == drivers::Direction::rx ? rx : tx) += b.size();
  }
};

// The head's timings, shortened (alive period, boot, centring, spin-up).
sim::SeanetHeadOptions fast_head() {
  sim::SeanetHeadOptions o;
  o.baud = 0;
  o.alive_period = 150ms;
  o.boot_time = 100ms;
  o.centring_time = 200ms;
  o.configure_time = 100ms;
  return o;
}

// The driver's timeouts, shortened in proportion.
SeanetOptions fast_driver() {
  SeanetOptions o;
  o.head.range_m = 5.0;
  o.head.bins = 100;
  auto& t = o.timeouts;
  t.listen = 600ms;
  t.reboot_settle = 50ms;
  t.reboot = 3000ms;
  t.version_resend = 200ms;
  t.version = 800ms;
  t.bbuser_resend = 400ms;
  t.bbuser = 1500ms;
  t.head_command = 1500ms;
  t.reconfigure = 400ms;
  t.data = 500ms;  // generous: the machine running the tests may be busy
  t.second_reply_gap = 300ms;
  t.silence = 700ms;
  t.mot_err_interval = 300ms;
  return o;
}

struct SonarPty : testing::Test {
  boost::asio::io_context io;
  test::TempDir dir;
  drivers::Bus bus;
  CountingSink raw;
  std::vector<protocol::SonarPing> pings;
  std::vector<std::int64_t> ping_times;
  std::vector<DeviceState> states;
  std::unique_ptr<sim::SeanetHead> head;
  SeanetDriver* driver = nullptr;
  std::unique_ptr<drivers::DeviceSession> session;

  void SetUp() override {
    bus.subscribe([this](std::string_view, const protocol::Record& r) {
      if (const auto* p = std::get_if<protocol::SonarPing>(&r)) {
        pings.push_back(*p);
        ping_times.push_back(p->time.steady_ns);
      }
      if (const auto* e = std::get_if<protocol::DeviceEvent>(&r)) states.push_back(e->state);
    });
  }

  void make_head(sim::SeanetHeadOptions o = fast_head()) {
    o.link = dir / "sonar";
    if (!o.scene) {
      test::PoolScene::Options pool;
      pool.seed = o.seed;
      o.scene = std::make_shared<test::PoolScene>(pool);
    }
    auto h = sim::SeanetHead::create(io, std::move(o));
    ASSERT_TRUE(h) << h.error().message();
    head = std::move(*h);
  }

  void make_session(SeanetOptions o = fast_driver()) {
    auto d = std::make_unique<SeanetDriver>(o);
    driver = d.get();
    drivers::DeviceConfig c;
    c.serial.path = (dir / "sonar").string();
    c.serial.baud = 115200;
    session = std::make_unique<drivers::DeviceSession>(io, "sonar", c.describe_link(),
                                                       c.transport_factory(), std::move(d), raw,
                                                       bus, drivers::ReopenBackoff{50ms, 300ms});
    session->start();
  }

  bool wait_pings(std::size_t n, std::chrono::milliseconds timeout = 8s) {
    return test::run_until(
        io, [&] { return pings.size() >= n; }, timeout);
  }
  bool wait_phase(SeanetPhase p, std::chrono::milliseconds timeout = 8s) {
    return test::run_until(
        io, [&] { return driver->phase() == p; }, timeout);
  }
  std::uint64_t counter(const std::string& name) const {
    const auto st = session->status();
    auto it = st.driver_counters.find(name);
    return it == st.driver_counters.end() ? 0 : it->second;
  }
  std::uint64_t commands(seanet::MessageType t) const {
    auto it = head->stats().commands.find(static_cast<std::uint8_t>(t));
    return it == head->stats().commands.end() ? 0 : it->second;
  }
  // The intensities the scene gave the head for its ping number `index` at `bearing`.
  std::vector<std::uint8_t> scene_bins(const protocol::SonarPing& p, std::uint64_t index,
                                       std::uint64_t seed = 1) const {
    test::PoolScene::Options po;
    po.seed = seed;
    test::PoolScene scene(po);
    sim::SceneRequest r;
    r.bearing = p.bearing;
    r.angle_rad = p.head_angle_rad();
    r.bins = p.intensities.size();
    r.bin_length_m = seanet::bin_length_for(p.ad_interval, 1500.0);
    r.ping_index = index;
    std::vector<std::uint8_t> bins(r.bins);
    scene.render(r, bins);
    return bins;
  }
  void expect_handshake_order() const {
    // reboot, then version (possibly resent), BBUser, head command, then data requests.
    const auto& log = head->stats().command_log;
    ASSERT_GE(log.size(), 5u);
    auto pos = [&](seanet::MessageType t) {
      return std::find(log.begin(), log.end(), static_cast<std::uint8_t>(t)) - log.begin();
    };
    EXPECT_EQ(log.front(), static_cast<std::uint8_t>(seanet::MessageType::reboot));
    EXPECT_LT(pos(seanet::MessageType::reboot), pos(seanet::MessageType::send_version));
    EXPECT_LT(pos(seanet::MessageType::send_version), pos(seanet::MessageType::send_bbuser));
    EXPECT_LT(pos(seanet::MessageType::send_bbuser), pos(seanet::MessageType::head_command));
    EXPECT_LT(pos(seanet::MessageType::head_command), pos(seanet::MessageType::send_data));
  }
};

// A scene that takes `sleep` to render every `every`-th ping: a busy machine, or a slow echo
// model.
struct SlowScene final : sim::SonarScene {
  int every = 1;
  std::chrono::milliseconds sleep{};
  int renders = 0;
  void render(const sim::SceneRequest&, std::span<std::uint8_t> out) override {
    if (++renders % every == 0) std::this_thread::sleep_for(sleep);
    std::fill(out.begin(), out.end(), std::uint8_t{0});
  }
};

}  // namespace

TEST_F(SonarPty, ReferenceTimingsAt115200BaudHandshakeAndPacedDataLoop) {
  sim::SeanetHeadOptions h;  // the head's realistic timings: alive 1 s, boot, centring
  make_head(h);
  SeanetOptions o;  // the driver's reference timeouts
  o.decoder.mounting.orientation = protocol::SonarOrientation::vertical_athwartships;
  o.decoder.mounting.offset_forward_m = 0.3;
  make_session(o);
  ASSERT_TRUE(wait_pings(25, 20s))
      << "phase " << drivers::sonar::phase_name(driver->phase()) << ", pings " << pings.size();
  EXPECT_EQ(session->state(), DeviceState::streaming);
  expect_handshake_order();
  EXPECT_EQ(head->stats().ignored_head_commands, 0u);  // strict head: the order was right
  EXPECT_EQ(head->stats().overlapping_requests, 0u);   // one mtSendData in flight, always
  EXPECT_TRUE(driver->head_is_dst());
  EXPECT_EQ(driver->replies_per_request(), 1);  // detected
  // 400 bins: 445-byte lines, 38.6 ms each on the wire: the head's output is paced.
  const double span_s = static_cast<double>(ping_times[24] - ping_times[4]) * 1e-9;
  EXPECT_GE(span_s, 20 * 445 * 10 / 115200.0 * 0.95);
  for (const auto& p : pings) {
    EXPECT_EQ(p.mounting.orientation, protocol::SonarOrientation::vertical_athwartships);
    EXPECT_DOUBLE_EQ(p.mounting.offset_forward_m, 0.3);
    EXPECT_EQ(p.intensities.size(), 400u);
    EXPECT_EQ(p.head_type, seanet::kHeadTypeDst);
    EXPECT_NEAR(p.bin_length_m, driver->plan()->bin_length_m, 1e-12);
  }
  const auto st = session->status();
  EXPECT_EQ(st.writes_refused, 0u);
  EXPECT_EQ(st.bad_frames, 0u);
  EXPECT_EQ(st.decode_errors, 0u);
}

TEST_F(SonarPty, EveryScanlineArrivesIntactAndInOrder) {
  make_head();
  make_session();
  ASSERT_TRUE(wait_pings(40));
  // The head's n-th ping is the scene's ping n: compare every bin of every line.
  for (std::size_t i = 0; i < pings.size(); ++i) {
    ASSERT_EQ(pings[i].intensities, scene_bins(pings[i], i)) << "ping " << i;
  }
  // Continuous scan, step 16, clockwise: consecutive bearings 16 apart.
  for (std::size_t i = 1; i < pings.size(); ++i) {
    EXPECT_EQ((pings[i].bearing - pings[i - 1].bearing + 6400) % 6400, 16) << i;
  }
  EXPECT_EQ(head->stats().overlapping_requests, 0u);
}

TEST_F(SonarPty, LenientHeadTakesAHeadCommandFirstAndStrictOneDoesNot) {
  for (const bool strict : {true, false}) {
    auto o = fast_head();
    o.strict = strict;
    make_head(o);
    // Wait until the head is up, then send only a head command, as ACFR and McGill do.
    ASSERT_TRUE(test::run_until(
        io, [&] { return head->stats().alives >= 3; }, 3s));
    drivers::SerialSettings s;
    s.path = head->path();
    auto t = drivers::SerialTransport::open(io, s);
    ASSERT_TRUE(t) << t.error().message();
    (*t)->start({[] {}, [](protocol::Bytes, protocol::RxTime) {},
                 [](std::error_code, const std::string&) {}});
    auto plan = seanet::plan_head_command(seanet::HeadSettings{}, true);
    ASSERT_TRUE((*t)->send(seanet::encode_head_command(plan->command)));
    ASSERT_TRUE(test::run_until(
        io, [&] { return commands(seanet::MessageType::head_command) == 1; }, 2s));
    if (strict) {
      // Refused on arrival, so no spin-up ever starts: wait for the refusal, then for two more
      // alives, which must still ask for parameters.
      ASSERT_TRUE(test::run_until(
          io, [&] { return head->stats().ignored_head_commands == 1; }, 5s));
      const auto alives = head->stats().alives;
      ASSERT_TRUE(test::run_until(
          io, [&] { return head->stats().alives >= alives + 2; }, 5s));
      EXPECT_FALSE(head->configured()) << "strict";
      EXPECT_NE(head->head_inf() & protocol::SonarAlive::kNoParams, 0) << "strict";
    } else {
      // Taken: the head spins up, then its parameters are set and NoParams clears.
      ASSERT_TRUE(test::run_until(
          io, [&] { return head->configured(); }, 5s))
          << "lenient";
      EXPECT_EQ(head->stats().ignored_head_commands, 0u) << "lenient";
      EXPECT_EQ(head->head_inf() & protocol::SonarAlive::kNoParams, 0) << "lenient";
    }
    (*t)->close();
    head.reset();
  }
}

TEST_F(SonarPty, DriverWorksWithALenientHeadToo) {
  auto o = fast_head();
  o.strict = false;
  make_head(o);
  make_session();
  ASSERT_TRUE(wait_pings(10));
  expect_handshake_order();
}

TEST_F(SonarPty, TwoRepliesPerRequestAreDetectedAndOneRequestStaysInFlight) {
  auto h = fast_head();
  h.replies_per_request = 2;
  make_head(h);
  make_session();  // detect
  ASSERT_TRUE(wait_pings(40));
  EXPECT_EQ(driver->replies_per_request(), 2);
  EXPECT_EQ(head->stats().overlapping_requests, 0u);
  // Two lines per request: the requests are about half the lines.
  const auto requests = commands(seanet::MessageType::send_data);
  EXPECT_LE(requests, pings.size() / 2 + 3);
  EXPECT_GE(counter("two_reply_requests"), 15u);
  for (std::size_t i = 0; i < pings.size(); ++i) {
    ASSERT_EQ(pings[i].intensities, scene_bins(pings[i], i)) << i;
  }
}

TEST_F(SonarPty, ConfiguredReplyCountsWorkAgainstTheMatchingHead) {
  for (const int replies : {1, 2}) {
    auto h = fast_head();
    h.replies_per_request = replies;
    make_head(h);
    auto o = fast_driver();
    o.replies_per_request = replies;
    pings.clear();
    make_session(o);
    ASSERT_TRUE(wait_pings(20)) << replies;
    EXPECT_EQ(head->stats().overlapping_requests, 0u);
    EXPECT_EQ(counter("second_reply_missing"), 0u) << replies;
    EXPECT_EQ(counter("re_requests"), 0u) << replies;
    session.reset();
    head.reset();
  }
}

TEST_F(SonarPty, FourBitDataWithEitherNibbleOrder) {
  for (const auto order : {seanet::NibbleOrder::high_first, seanet::NibbleOrder::low_first}) {
    auto h = fast_head();
    h.nibble_order = order;
    make_head(h);
    auto o = fast_driver();
    o.head.adc8 = false;
    o.decoder.nibble_order = order;
    pings.clear();
    make_session(o);
    ASSERT_TRUE(wait_pings(10));
    for (std::size_t i = 0; i < pings.size(); ++i) {
      ASSERT_FALSE(pings[i].adc8);
      ASSERT_EQ(pings[i].intensities.size(), 100u);
      // The head quantised the scene to 4 bits; decoded, every bin is within half a step.
      const auto want = scene_bins(pings[i], i);
      for (std::size_t b = 0; b < want.size(); ++b) {
        ASSERT_EQ(pings[i].intensities[b] % 17, 0);
        ASSERT_LE(std::abs(pings[i].intensities[b] - want[b]), 9) << "ping " << i << " bin " << b;
      }
    }
    session.reset();
    head.reset();
  }
}

TEST_F(SonarPty, OlderHeadGetsItsHeadTypeAndTurnsTheSectorItsWay) {
  auto h = fast_head();
  h.model = sim::SeanetModel::seaking_2005;
  make_head(h);
  auto o = fast_driver();
  o.head.continuous = false;
  o.head.left_limit_deg = -4.5;  // 3120
  o.head.right_limit_deg = 4.5;  // 3280
  o.head.step = 64;
  make_session(o);
  ASSERT_TRUE(wait_pings(12));
  EXPECT_FALSE(driver->head_is_dst());
  EXPECT_EQ(head->params()->hd_type, seanet::kHeadTypeImaging);
  std::vector<std::uint16_t> b;
  for (std::size_t i = 0; i < 9; ++i) b.push_back(pings[i].bearing);
  // From 3200 right: 3264, then 3328 would pass 3280: 3264 again; left to 3136, 3072 (past
  // 3120), 3072 again, and back.
  EXPECT_EQ(b, (std::vector<std::uint16_t>{3200, 3264, 3264, 3200, 3136, 3072, 3072, 3136, 3200}));
  for (const auto& p : pings) EXPECT_EQ(p.head_type, seanet::kHeadTypeImaging);
}

TEST_F(SonarPty, GarbageOnTheLineCostsNoScanline) {
  make_head();
  make_session();
  ASSERT_TRUE(wait_pings(5));
  for (int i = 0; i < 10; ++i) {
    head->inject_garbage(300);
    ASSERT_TRUE(wait_pings(5 + 3 * static_cast<std::size_t>(i + 1)));
  }
  EXPECT_GT(session->status().skipped_bytes, 2000u);
  for (std::size_t i = 0; i < pings.size(); ++i) {
    ASSERT_EQ(pings[i].intensities, scene_bins(pings[i], i)) << i;
  }
  EXPECT_EQ(driver->phase(), SeanetPhase::scanning);
}

TEST_F(SonarPty, DroppedBytesAndACorruptedLengthAreRecoveredByReRequesting) {
  auto o = fast_driver();
  o.replies_per_request = 1;
  make_head();
  make_session(o);
  ASSERT_TRUE(wait_pings(5));
  head->drop_bytes_next(40);
  ASSERT_TRUE(wait_pings(12));
  head->corrupt_length_next();
  ASSERT_TRUE(wait_pings(20));
  const auto st = session->status();
  EXPECT_GE(st.bad_frames, 2u);
  EXPECT_GE(counter("re_requests"), 1u);  // at least one of the two lost packets was a line
  EXPECT_EQ(driver->phase(), SeanetPhase::scanning);
  EXPECT_EQ(head->stats().overlapping_requests, 0u);
}

TEST_F(SonarPty, SilentHeadIsReRequestedThenHandshakenAgain) {
  make_head();
  make_session();
  ASSERT_TRUE(wait_pings(5));
  const auto reboots = commands(seanet::MessageType::reboot);
  head->set_silent(true);
  ASSERT_TRUE(wait_phase(SeanetPhase::listening, 4s));
  EXPECT_GE(counter("re_requests"), 1u);
  EXPECT_TRUE(test::run_until(
      io, [&] { return session->state() == DeviceState::silent; }, 3s));
  const std::size_t before = pings.size();
  head->set_silent(false);
  ASSERT_TRUE(wait_pings(before + 10));
  EXPECT_GT(commands(seanet::MessageType::reboot), reboots);  // a fresh handshake
  EXPECT_EQ(session->state(), DeviceState::streaming);
}

TEST_F(SonarPty, MotorErrorGetsTheParametersSentAgain) {
  make_head();
  make_session();
  ASSERT_TRUE(wait_pings(5));
  const auto head_commands = commands(seanet::MessageType::head_command);
  head->inject_motor_error(400);
  ASSERT_TRUE(test::run_until(
      io, [&] { return commands(seanet::MessageType::head_command) > head_commands; }, 3s));
  const std::size_t after = pings.size();
  ASSERT_TRUE(wait_pings(after + 10));
  EXPECT_GE(counter("mot_err"), 1u);
  EXPECT_GE(counter("reconfigures"), 1u);
  bool flagged = false;
  for (const auto& p : pings) flagged |= p.motor_error();
  EXPECT_TRUE(flagged);
  for (std::size_t i = after + 2; i < pings.size(); ++i) EXPECT_FALSE(pings[i].motor_error()) << i;
}

TEST_F(SonarPty, RebootInMidScanIsNoticedAndScanningResumes) {
  make_head();
  make_session();
  ASSERT_TRUE(wait_pings(5));
  head->reboot_now();
  ASSERT_TRUE(test::run_until(
      io, [&] { return driver->phase() != SeanetPhase::scanning; }, 3s));
  const std::size_t before = pings.size();
  ASSERT_TRUE(wait_pings(before + 10));
  EXPECT_EQ(driver->phase(), SeanetPhase::scanning);
  EXPECT_GE(counter("head_resets") + counter("data_timeouts") + counter("silences"), 1u);
  EXPECT_EQ(head->stats().overlapping_requests, 0u);
}

TEST_F(SonarPty, CablePulledAndPutBackReopensAndHandshakesAgain) {
  make_head();
  make_session();
  ASSERT_TRUE(wait_pings(5));
  head->hangup();
  ASSERT_TRUE(test::run_until(
      io, [&] { return session->state() == DeviceState::absent; }, 3s));
  test::run_for(io, 200ms);
  ASSERT_FALSE(head->reappear());
  const std::size_t before = pings.size();
  ASSERT_TRUE(wait_pings(before + 10));
  EXPECT_EQ(session->status().reconnects, 1u);
  EXPECT_GE(commands(seanet::MessageType::reboot), 2u);  // each connection boots the head
}

TEST_F(SonarPty, HeadThatStopsItsAlivesWhileScanningKeepsScanning) {
  auto h = fast_head();
  h.alives_while_scanning = false;  // as the real 2017 DST capture shows (§3)
  make_head(h);
  make_session();
  ASSERT_TRUE(wait_pings(30));
  const auto alives = head->stats().alives;
  ASSERT_TRUE(wait_pings(60));
  EXPECT_EQ(head->stats().alives, alives);  // none while scanning
  EXPECT_EQ(driver->phase(), SeanetPhase::scanning);
  // MotErr now: no alive will confirm the re-sent parameters; the driver resumes on its own.
  head->inject_motor_error(100);
  ASSERT_TRUE(test::run_until(
      io, [&] { return counter("reconfigure_unconfirmed") >= 1; }, 3s));
  const std::size_t before = pings.size();
  ASSERT_TRUE(wait_pings(before + 10));
}

TEST_F(SonarPty, DecodeCountersAndRawBytesReachTheStatus) {
  make_head();
  make_session();
  ASSERT_TRUE(wait_pings(10));
  const auto st = session->status();
  EXPECT_EQ(st.bytes_in, raw.rx);  // every byte logged before it was parsed
  // A command is logged when it is handed to the port and counted out when its write completes:
  // one may be in flight now, and between two commands the counts meet.
  EXPECT_LE(st.bytes_out, raw.tx);
  EXPECT_TRUE(test::run_until(
      io, [&] { return session->status().bytes_out == raw.tx; }, 2s));
  EXPECT_GT(st.records, 10u);
  EXPECT_EQ(st.writes_refused, 0u);
  EXPECT_EQ(head->stats().bad_input, 0u);  // everything cavemap sent was a good command
}

// The simulated head keeps a real head's ping rate when the machine wakes it late: what a late
// ping lost is taken off the next ping's wait. A ping here lasts about 11 ms (100 bins over 5 m,
// step 16) and is rendered while it runs; a 15 ms stall every fourth ping sends that ping some
// 4 ms late, which would otherwise lose about 9 % of the pings commanded.
TEST_F(SonarPty, ALateWakeUpIsMadeUpByTheNextPing) {
  auto scene = std::make_shared<SlowScene>();
  scene->every = 4;
  scene->sleep = 15ms;
  auto o = fast_head();
  o.scene = scene;
  make_head(o);
  make_session();
  ASSERT_TRUE(wait_pings(150, 20s));
  const auto& st = head->stats();
  EXPECT_GT(st.pings_late, st.pings / 6) << "the stalls made pings late";
  EXPECT_LT(st.pings_lost, 0.03 * static_cast<double>(st.pings))
      << st.pings_lost << " pings lost of " << st.pings << " sent";
}

// A render slower than a whole ping cannot be made up: the time beyond it is counted lost, so
// pings sent plus pings lost is what a head that kept up would have sent (30 ms against about
// 11 ms: some 1.7 pings lost for each one sent).
TEST_F(SonarPty, ARenderSlowerThanAPingLosesPingsAndSaysHowMany) {
  auto scene = std::make_shared<SlowScene>();
  scene->sleep = 30ms;
  auto o = fast_head();
  o.scene = scene;
  make_head(o);
  make_session();
  ASSERT_TRUE(wait_pings(40, 20s));
  const auto& st = head->stats();
  EXPECT_GT(st.pings_lost, 1.2 * static_cast<double>(st.pings))
      << st.pings_lost << " pings lost of " << st.pings << " sent";
  EXPECT_LT(st.pings_lost, 4.0 * static_cast<double>(st.pings))
      << st.pings_lost << " pings lost of " << st.pings << " sent";
}

// The head renders what a scene shows it: without one it is not made.
TEST_F(SonarPty, AHeadWithoutASceneIsRefused) {
  sim::SeanetHeadOptions o = fast_head();
  o.link = dir / "sonar";
  auto h = sim::SeanetHead::create(io, std::move(o));
  ASSERT_FALSE(h);
  EXPECT_EQ(h.error(), std::make_error_code(std::errc::invalid_argument));
}
