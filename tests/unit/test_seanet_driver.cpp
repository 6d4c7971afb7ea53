// The SeaNet driver's state machine against a scripted context: every phase, every timeout with
// the value of docs/protocols/seanet.md §3, both reply modes and their detection, and every
// recovery path, without waiting for real time (the pty tests run the same driver against the
// simulated head).

#include <gtest/gtest.h>

#include <map>

#include <spdlog/sinks/null_sink.h>
#include <nlohmann/json.hpp>

#include "cavemap/drivers/sonar/seanet_driver.hpp"
#include "cavemap/protocol/seanet/commands.hpp"
#include "cavemap/protocol/seanet/decoder.hpp"
#include "cavemap/protocol/seanet/packet.hpp"
#include "cavemap/protocol/seanet/replies.hpp"

using namespace cavemap;
using namespace std::chrono_literals;
namespace seanet = protocol::seanet;
using drivers::sonar::SeanetDriver;
using drivers::sonar::SeanetOptions;
using drivers::sonar::SeanetPhase;
using protocol::DeviceState;
using protocol::SonarAlive;

namespace {

class FakeContext final : public drivers::DriverContext {
 public:
  std::vector<protocol::ByteVector> sent;
  std::vector<std::pair<DeviceState, std::string>> states;
  std::map<int, std::chrono::milliseconds> timers;  // armed timers
  std::map<std::string, std::uint64_t> counters;
  protocol::RxTime clock{1'000'000'000, 1'700'000'000'000'000'000};
  std::shared_ptr<spdlog::logger> logger =
      std::make_shared<spdlog::logger>("test", std::make_shared<spdlog::sinks::null_sink_mt>());
  drivers::Environment env;

  bool send(protocol::ByteVector bytes) override {
    sent.push_back(std::move(bytes));
    return true;
  }
  void set_state(DeviceState s, std::string_view why) override {
    states.emplace_back(s, std::string(why));
  }
  void start_timer(int id, std::chrono::milliseconds after) override { timers[id] = after; }
  void cancel_timer(int id) override { timers.erase(id); }
  std::error_code set_baud(unsigned) override { return {}; }
  void publish(protocol::Record) override {}
  void count(std::string_view c, std::uint64_t n) override { counters[std::string(c)] += n; }
  [[nodiscard]] protocol::RxTime now() const override { return clock; }
  [[nodiscard]] spdlog::logger& log() override { return *logger; }
  [[nodiscard]] const drivers::Environment& environment() const override { return env; }

  void advance(std::chrono::milliseconds d) {
    clock.steady_ns += std::chrono::duration_cast<std::chrono::nanoseconds>(d).count();
    clock.utc_ns += std::chrono::duration_cast<std::chrono::nanoseconds>(d).count();
  }
  [[nodiscard]] std::uint8_t last_type() const {
    return sent.empty() ? 0 : sent.back()[seanet::kOffType];
  }
  [[nodiscard]] std::size_t count_of(seanet::MessageType t) const {
    std::size_t n = 0;
    for (const auto& s : sent) n += s[seanet::kOffType] == static_cast<std::uint8_t>(t);
    return n;
  }
};

constexpr auto type = [](seanet::MessageType t) { return static_cast<std::uint8_t>(t); };

struct Driver : testing::Test {
  FakeContext ctx;
  std::unique_ptr<SeanetDriver> driver;

  void make(SeanetOptions o = {}) {
    driver = std::make_unique<SeanetDriver>(o);
    (void)driver->make_framer();
    (void)driver->make_decoder();
    driver->on_open(ctx);
  }
  void record(protocol::Record r) { driver->on_record(r, ctx); }
  void alive(std::uint8_t head_inf) {
    SonarAlive a;
    a.head_inf = head_inf;
    record(a);
  }
  protocol::SonarPing ping(std::uint8_t status = seanet::head_status::kAdc8) {
    protocol::SonarPing p;
    p.head_status = status;
    p.hd_ctrl = driver->plan() ? driver->plan()->command.hd_ctrl : 0;
    p.intensities.assign(10, 1);
    protocol::Record r = p;
    driver->on_record(r, ctx);
    return std::get<protocol::SonarPing>(r);
  }
  void fire(int id) {
    ASSERT_TRUE(ctx.timers.contains(id)) << "timer " << id << " is not armed";
    ctx.advance(ctx.timers[id]);
    ctx.timers.erase(id);
    driver->on_timer(id, ctx);
  }
  static constexpr std::uint8_t kCentring =
      SonarAlive::kInCentre | SonarAlive::kMotoring | SonarAlive::kMotorOn | SonarAlive::kNoParams;
  static constexpr std::uint8_t kReady =
      SonarAlive::kCentred | SonarAlive::kMotorOn | SonarAlive::kNoParams;
  static constexpr std::uint8_t kSentCfg = kReady | SonarAlive::kSentCfg;
  static constexpr std::uint8_t kConfigured = SonarAlive::kMotorOn | SonarAlive::kSentCfg;

  // Runs the handshake to scanning; returns with the first mtSendData sent.
  void handshake(bool dst = true) {
    alive(kCentring);
    ASSERT_EQ(driver->phase(), SeanetPhase::rebooting);
    ctx.advance(1100ms);
    alive(kReady);
    ASSERT_EQ(driver->phase(), SeanetPhase::version);
    record(protocol::SonarVersion{});
    ASSERT_EQ(driver->phase(), SeanetPhase::bbuser);
    protocol::SonarBBUser bb;
    bb.is_dst = dst;
    record(bb);
    alive(kSentCfg);
    ASSERT_EQ(driver->phase(), SeanetPhase::configuring);
    alive(kConfigured);
    ASSERT_EQ(driver->phase(), SeanetPhase::scanning);
    ASSERT_EQ(ctx.last_type(), type(seanet::MessageType::send_data));
  }
};

}  // namespace

TEST_F(Driver, HandshakeFollowsTheReferenceOrderWithItsTimeouts) {
  make();
  EXPECT_EQ(driver->phase(), SeanetPhase::listening);
  EXPECT_EQ(ctx.timers[SeanetDriver::kPhaseTimer], 3000ms);  // a few alive periods
  EXPECT_EQ(ctx.states.back().first, DeviceState::handshaking);
  alive(kCentring);
  EXPECT_EQ(driver->phase(), SeanetPhase::rebooting);
  EXPECT_EQ(ctx.sent.back(), seanet::encode_reboot());
  EXPECT_EQ(ctx.timers[SeanetDriver::kPhaseTimer], 30000ms);  // ENSTA TIMEOUT_REBOOT
  // Within the first second after the reboot, alives are not trusted.
  alive(kReady);
  EXPECT_EQ(driver->phase(), SeanetPhase::rebooting);
  ctx.advance(1000ms);
  alive(kCentring);                       // still centring
  alive(kReady | SonarAlive::kMotoring);  // centred but moving
  alive(kSentCfg);                        // SentCfg = 1: not a fresh boot
  EXPECT_EQ(driver->phase(), SeanetPhase::rebooting);
  alive(kReady);
  EXPECT_EQ(driver->phase(), SeanetPhase::version);
  EXPECT_EQ(ctx.sent.back(), seanet::encode_send_version());
  EXPECT_EQ(ctx.timers[SeanetDriver::kPhaseTimer], 4000ms);   // ENSTA per-message timeout
  EXPECT_EQ(ctx.timers[SeanetDriver::kResendTimer], 1000ms);  // resent once a second
  fire(SeanetDriver::kResendTimer);
  fire(SeanetDriver::kResendTimer);
  EXPECT_EQ(ctx.count_of(seanet::MessageType::send_version), 3u);
  record(protocol::SonarVersion{});
  EXPECT_EQ(driver->phase(), SeanetPhase::bbuser);
  EXPECT_EQ(ctx.sent.back(), seanet::encode_send_bbuser());
  EXPECT_EQ(ctx.timers[SeanetDriver::kPhaseTimer], 10000ms);  // ENSTA TIMEOUT_BBUSER
  alive(kSentCfg);  // SentCfg before the BBUser reply itself: wait for the reply
  EXPECT_EQ(driver->phase(), SeanetPhase::bbuser);
  protocol::SonarBBUser bb;
  bb.is_dst = true;
  record(bb);
  record(protocol::SonarOther{});  // the DST's FPGA messages are fine anywhere
  EXPECT_EQ(driver->phase(), SeanetPhase::bbuser);
  alive(kSentCfg);
  EXPECT_EQ(driver->phase(), SeanetPhase::configuring);
  EXPECT_TRUE(driver->head_is_dst());
  ASSERT_TRUE(driver->plan());
  EXPECT_EQ(driver->plan()->command.hd_type, seanet::kHeadTypeDst);
  EXPECT_EQ(ctx.sent.back(), seanet::encode_head_command(driver->plan()->command));
  EXPECT_EQ(ctx.sent.back().size(), 82u);
  EXPECT_EQ(ctx.timers[SeanetDriver::kPhaseTimer], 10000ms);  // ENSTA TIMEOUT_HEADCOMMAND
  alive(kSentCfg | SonarAlive::kMotoring);                    // NoParams still set: spinning up
  EXPECT_EQ(driver->phase(), SeanetPhase::configuring);
  alive(kConfigured);
  EXPECT_EQ(driver->phase(), SeanetPhase::scanning);
  EXPECT_EQ(ctx.states.back().first, DeviceState::streaming);
  EXPECT_EQ(ctx.last_type(), type(seanet::MessageType::send_data));
  EXPECT_EQ(ctx.timers[SeanetDriver::kDataTimer], 1000ms);  // ROCK-orogen acquisition_timeout
  EXPECT_FALSE(ctx.timers.contains(SeanetDriver::kPhaseTimer));
  // Every byte the driver wrote is a host command it may send.
  for (const auto& s : ctx.sent) EXPECT_TRUE(driver->may_send(s));
}

TEST_F(Driver, OneReplyModeSendsTheNextRequestOnEachReply) {
  SeanetOptions o;
  o.replies_per_request = 1;
  make(o);
  handshake();
  for (int i = 0; i < 5; ++i) {
    const std::size_t before = ctx.count_of(seanet::MessageType::send_data);
    ping();
    EXPECT_EQ(ctx.count_of(seanet::MessageType::send_data), before + 1);
  }
  EXPECT_EQ(driver->replies_per_request(), 1);
  EXPECT_FALSE(ctx.timers.contains(SeanetDriver::kGapTimer));
}

TEST_F(Driver, TwoReplyModeWaitsForTheSecondReplyOrTheGap) {
  SeanetOptions o;
  o.replies_per_request = 2;
  o.timeouts.second_reply_gap = 250ms;
  make(o);
  handshake();
  const std::size_t first = ctx.count_of(seanet::MessageType::send_data);
  ping();
  EXPECT_EQ(ctx.count_of(seanet::MessageType::send_data), first);  // one in flight, still
  EXPECT_EQ(ctx.timers[SeanetDriver::kGapTimer], 250ms);
  EXPECT_FALSE(ctx.timers.contains(SeanetDriver::kDataTimer));
  ping();
  EXPECT_EQ(ctx.count_of(seanet::MessageType::send_data), first + 1);
  EXPECT_EQ(ctx.counters["two_reply_requests"], 1u);
  // Only one reply arrives: the gap ends the request.
  ping();
  fire(SeanetDriver::kGapTimer);
  EXPECT_EQ(ctx.count_of(seanet::MessageType::send_data), first + 2);
  EXPECT_EQ(ctx.counters["second_reply_missing"], 1u);
  EXPECT_EQ(driver->replies_per_request(), 2);
}

TEST_F(Driver, ReplyCountIsDetectedEitherWay) {
  make();  // replies_per_request = 0: detect
  handshake();
  EXPECT_EQ(driver->replies_per_request(), 0);
  // Three requests answered once each: a 1-reply head.
  for (int i = 0; i < 3; ++i) {
    ping();
    ASSERT_TRUE(ctx.timers.contains(SeanetDriver::kGapTimer));
    fire(SeanetDriver::kGapTimer);
  }
  EXPECT_EQ(driver->replies_per_request(), 1);
  EXPECT_EQ(ctx.states.back().second, "scanning, 1 reply per request");

  // A fresh connection to a 2-reply head.
  ctx = FakeContext{};
  make();
  handshake();
  ping();
  ping();
  EXPECT_EQ(driver->replies_per_request(), 2);
  EXPECT_EQ(ctx.states.back().second, "scanning, 2 replies per request");
}

TEST_F(Driver, AutomaticGapCoversTwoPingTimesAtTheLinesBaud) {
  make();
  handshake(false);
  ping();
  // Defaults: 20 m, 400 bins: echo 2 * 20.16 m / 1500 = 26.9 ms, line (445 bytes) at 115200 =
  // 38.6 ms; twice that plus 100 ms.
  const auto gap = ctx.timers[SeanetDriver::kGapTimer];
  EXPECT_GE(gap, 225ms);
  EXPECT_LE(gap, 235ms);
}

TEST_F(Driver, DataTimeoutsReRequestThenHandshakeAgain) {
  SeanetOptions o;
  o.replies_per_request = 1;
  make(o);
  handshake();
  const std::size_t before = ctx.count_of(seanet::MessageType::send_data);
  for (int i = 0; i < 3; ++i) fire(SeanetDriver::kDataTimer);
  EXPECT_EQ(ctx.count_of(seanet::MessageType::send_data), before + 3);
  EXPECT_EQ(ctx.counters["re_requests"], 3u);
  EXPECT_EQ(driver->phase(), SeanetPhase::scanning);
  fire(SeanetDriver::kDataTimer);  // the fourth: give up on the data loop
  EXPECT_EQ(driver->phase(), SeanetPhase::listening);
  EXPECT_EQ(ctx.counters["data_timeouts"], 1u);
  // A reply resets the count.
  handshake();
  fire(SeanetDriver::kDataTimer);
  fire(SeanetDriver::kDataTimer);
  ping();
  fire(SeanetDriver::kDataTimer);
  fire(SeanetDriver::kDataTimer);
  fire(SeanetDriver::kDataTimer);
  EXPECT_EQ(driver->phase(), SeanetPhase::scanning);
}

TEST_F(Driver, StareModeWaitsLongerForData) {
  SeanetOptions o;
  o.head.stare = true;
  make(o);
  handshake();
  EXPECT_EQ(ctx.timers[SeanetDriver::kDataTimer], 10000ms);  // LABUST ROS 2
}

TEST_F(Driver, EveryHandshakeTimeoutStartsOver) {
  make();
  fire(SeanetDriver::kPhaseTimer);  // no alive at all: reboot to make the head talk
  EXPECT_EQ(driver->phase(), SeanetPhase::rebooting);
  EXPECT_EQ(ctx.counters["listen_timeouts"], 1u);
  EXPECT_EQ(ctx.sent.back(), seanet::encode_reboot());
  fire(SeanetDriver::kPhaseTimer);
  EXPECT_EQ(driver->phase(), SeanetPhase::listening);
  EXPECT_EQ(ctx.counters["reboot_timeouts"], 1u);

  alive(kCentring);
  ctx.advance(1100ms);
  alive(kReady);
  ASSERT_EQ(driver->phase(), SeanetPhase::version);
  fire(SeanetDriver::kPhaseTimer);
  EXPECT_EQ(ctx.counters["version_timeouts"], 1u);
  EXPECT_EQ(driver->phase(), SeanetPhase::listening);

  alive(kCentring);
  ctx.advance(1100ms);
  alive(kReady);
  record(protocol::SonarVersion{});
  ASSERT_EQ(driver->phase(), SeanetPhase::bbuser);
  EXPECT_EQ(ctx.timers[SeanetDriver::kResendTimer], 4000ms);
  fire(SeanetDriver::kResendTimer);
  EXPECT_EQ(ctx.last_type(), type(seanet::MessageType::send_bbuser));
  fire(SeanetDriver::kPhaseTimer);
  EXPECT_EQ(ctx.counters["bbuser_timeouts"], 1u);

  alive(kCentring);
  ctx.advance(1100ms);
  alive(kReady);
  record(protocol::SonarVersion{});
  record(protocol::SonarBBUser{});
  alive(kSentCfg);
  ASSERT_EQ(driver->phase(), SeanetPhase::configuring);
  EXPECT_EQ(driver->plan()->command.hd_type, seanet::kHeadTypeImaging);
  fire(SeanetDriver::kPhaseTimer);
  EXPECT_EQ(ctx.counters["configure_timeouts"], 1u);
  EXPECT_EQ(driver->phase(), SeanetPhase::listening);
}

TEST_F(Driver, MotErrSendsTheParametersAgainAtMostOncePerInterval) {
  SeanetOptions o;
  o.replies_per_request = 1;
  make(o);
  handshake();
  const std::size_t commands = ctx.count_of(seanet::MessageType::head_command);
  ctx.advance(3000ms);
  ping(seanet::head_status::kAdc8 | seanet::head_status::kMotErr);
  EXPECT_EQ(ctx.counters["mot_err"], 1u);
  EXPECT_EQ(ctx.count_of(seanet::MessageType::head_command), commands + 1);
  EXPECT_EQ(driver->phase(), SeanetPhase::configuring);
  EXPECT_EQ(ctx.timers[SeanetDriver::kPhaseTimer], 1500ms);
  alive(kConfigured);  // NoParams = 0: back to data
  EXPECT_EQ(driver->phase(), SeanetPhase::scanning);
  // Another MotErr within 2 s: counted, data continues, no second command yet.
  ping(seanet::head_status::kAdc8 | seanet::head_status::kMotErr);
  EXPECT_EQ(ctx.count_of(seanet::MessageType::head_command), commands + 1);
  EXPECT_EQ(driver->phase(), SeanetPhase::scanning);
  // After the interval, the pending MotErr is acted on at the next completed request.
  ctx.advance(2500ms);
  ping();
  EXPECT_EQ(ctx.count_of(seanet::MessageType::head_command), commands + 2);
  // No alive confirms (a head that stops alives while scanning): resume anyway.
  fire(SeanetDriver::kPhaseTimer);
  EXPECT_EQ(driver->phase(), SeanetPhase::scanning);
  EXPECT_EQ(ctx.counters["reconfigure_unconfirmed"], 1u);
}

TEST_F(Driver, PowerLossAndAHeadResetWaitForTheHeadToBoot) {
  make();
  handshake();
  const std::size_t reboots = ctx.count_of(seanet::MessageType::reboot);
  ping(seanet::head_status::kHdPwrLoss);
  EXPECT_EQ(driver->phase(), SeanetPhase::rebooting);
  EXPECT_EQ(ctx.count_of(seanet::MessageType::reboot), reboots);  // it is rebooting already
  EXPECT_EQ(ctx.counters["power_loss"], 1u);
  ctx.advance(1100ms);
  alive(kReady);
  EXPECT_EQ(driver->phase(), SeanetPhase::version);

  ctx = FakeContext{};
  make();
  handshake();
  alive(kCentring);  // NoParams while scanning: the head rebooted by itself
  EXPECT_EQ(driver->phase(), SeanetPhase::rebooting);
  EXPECT_EQ(ctx.counters["head_resets"], 1u);
}

TEST_F(Driver, SilenceRestartsOnlyAHeadThatWasTalking) {
  make();
  driver->on_silent(ctx);
  EXPECT_EQ(driver->phase(), SeanetPhase::listening);
  alive(kCentring);
  driver->on_silent(ctx);  // booting heads go quiet
  EXPECT_EQ(driver->phase(), SeanetPhase::rebooting);
  EXPECT_EQ(ctx.counters["silences"], 0u);
  ctx.advance(1100ms);
  alive(kReady);
  record(protocol::SonarVersion{});
  record(protocol::SonarBBUser{});
  alive(kSentCfg);
  alive(kConfigured);
  ASSERT_EQ(driver->phase(), SeanetPhase::scanning);
  driver->on_silent(ctx);
  EXPECT_EQ(driver->phase(), SeanetPhase::listening);
  EXPECT_EQ(ctx.counters["silences"], 1u);
}

TEST_F(Driver, HeadDataInAnyPhaseIsStampedAndLeftToPublish) {
  SeanetOptions o;
  o.decoder.mounting.orientation = protocol::SonarOrientation::vertical_fore_aft;
  o.decoder.mounting.offset_down_m = 0.2;
  make(o);
  const auto p = ping();
  EXPECT_EQ(p.mounting, o.decoder.mounting);
  EXPECT_EQ(ctx.counters["head_data_outside_scanning"], 1u);
  EXPECT_EQ(driver->phase(), SeanetPhase::listening);
  EXPECT_TRUE(ctx.sent.empty());
}

TEST_F(Driver, ReportedHdCtrlIsComparedOnlyOnContAdc8AndInvert) {
  SeanetOptions o;
  o.replies_per_request = 1;
  make(o);
  handshake();
  protocol::SonarPing p;
  p.head_status = seanet::head_status::kAdc8;
  p.hd_ctrl = static_cast<std::uint16_t>(driver->plan()->command.hd_ctrl ^
                                         seanet::hd_ctrl::kScanRight);  // flips at turns (§9)
  protocol::Record r = p;
  driver->on_record(r, ctx);
  EXPECT_EQ(ctx.counters["hd_ctrl_mismatch"], 0u);
  // After a new handshake, a head that ignored cont is reported.
  ctx.timers.clear();
  driver->on_silent(ctx);
  handshake();
  p.hd_ctrl = static_cast<std::uint16_t>(driver->plan()->command.hd_ctrl ^ seanet::hd_ctrl::kCont);
  r = p;
  driver->on_record(r, ctx);
  EXPECT_EQ(ctx.counters["hd_ctrl_mismatch"], 1u);
}

TEST_F(Driver, WithoutRebootTheDriverWaitsForAReadyHead) {
  SeanetOptions o;
  o.reboot_on_connect = false;
  make(o);
  EXPECT_EQ(ctx.timers[SeanetDriver::kPhaseTimer], 30000ms);
  alive(kCentring);
  EXPECT_EQ(driver->phase(), SeanetPhase::listening);
  alive(kReady);
  EXPECT_EQ(driver->phase(), SeanetPhase::version);
  EXPECT_EQ(ctx.count_of(seanet::MessageType::reboot), 0u);
  // A head that never gets ready is rebooted after all.
  ctx = FakeContext{};
  make(o);
  fire(SeanetDriver::kPhaseTimer);
  EXPECT_EQ(ctx.count_of(seanet::MessageType::reboot), 1u);
  EXPECT_EQ(ctx.counters["ready_timeouts"], 1u);
}

TEST_F(Driver, DecoderCountersReachTheDeviceStatus) {
  make();
  auto decoder = driver->make_decoder();
  struct Null final : protocol::RecordSink {
    void on_record(protocol::Record&&) override {}
  } null;
  protocol::ByteVector odd = seanet::encode_alive(SonarAlive{});
  odd[seanet::kOffSequence] = 0x01;
  ASSERT_TRUE(decoder->decode(protocol::Frame{odd, {}}, null));
  alive(kCentring);
  EXPECT_EQ(ctx.counters["sequence_unexpected"], 1u);
  alive(kCentring);
  EXPECT_EQ(ctx.counters["sequence_unexpected"], 1u);  // reported once
}

TEST(SeanetDriverSafety, MaySendOnlyHostCommands) {
  SeanetDriver d{SeanetOptions{}};
  EXPECT_TRUE(d.may_send(seanet::encode_send_data(1)));
  EXPECT_TRUE(d.may_send(seanet::encode_stop_alives()));
  EXPECT_FALSE(d.may_send(seanet::encode_alive(SonarAlive{})));
  EXPECT_FALSE(d.may_send(protocol::as_bytes("$PVRTHRUST,100*00\r\n")));
  EXPECT_FALSE(d.may_send({}));
}
