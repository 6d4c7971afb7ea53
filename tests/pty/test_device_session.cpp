// DeviceSession over a pseudo-terminal with the test line driver: the invariant work every
// device gets (log first, frame, decode, publish, count), and the device going away and back.

#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "cavemap/drivers/clock.hpp"
#include "cavemap/drivers/device_config.hpp"
#include "cavemap/drivers/device_session.hpp"
#include "cavemap/sim/pty_endpoint.hpp"
#include "line_driver.hpp"
#include "test_support.hpp"

using namespace cavemap;
using namespace std::chrono_literals;
using protocol::DeviceState;

namespace {

struct RecordingSink final : drivers::RawSink {
  std::string rx, tx;
  std::vector<protocol::RxTime> rx_times;
  void on_raw(std::string_view, drivers::Direction d, protocol::RxTime t,
              protocol::Bytes b) override {
    if (d == drivers::Direction::rx) {
      rx.append(protocol::as_chars(b));
      rx_times.push_back(t);
    } else {
      tx.append(protocol::as_chars(b));
    }
  }
};

struct Session : testing::Test {
  boost::asio::io_context io;
  test::TempDir dir;
  drivers::Bus bus;
  RecordingSink raw;
  std::vector<std::string> lines;
  std::vector<DeviceState> states;
  std::unique_ptr<sim::PtyEndpoint> device;
  test::LineDriver* driver = nullptr;
  std::unique_ptr<drivers::DeviceSession> session;

  void SetUp() override {
    bus.subscribe([this](std::string_view dev, const protocol::Record& r) {
      EXPECT_EQ(dev, "sonar");
      if (const auto* a = std::get_if<protocol::SonarAux>(&r))
        lines.emplace_back(a->data.begin(), a->data.end());
      if (const auto* e = std::get_if<protocol::DeviceEvent>(&r)) states.push_back(e->state);
    });
  }

  void make_device(unsigned baud = 0) {
    auto d = sim::PtyEndpoint::create(io, {dir / "sonar", baud, 1 << 20});
    ASSERT_TRUE(d) << d.error().message();
    device = std::move(*d);
  }

  void make_session(std::chrono::milliseconds silence = 2s) {
    drivers::SerialSettings s;
    s.path = (dir / "sonar").string();
    auto drv = std::make_unique<test::LineDriver>(silence);
    driver = drv.get();
    drivers::DeviceConfig c;
    c.serial = s;
    session = std::make_unique<drivers::DeviceSession>(io, "sonar", c.describe_link(),
                                                       c.transport_factory(), std::move(drv), raw,
                                                       bus, drivers::ReopenBackoff{50ms, 500ms});
    session->start();
  }

  bool wait_state(DeviceState s, std::chrono::milliseconds timeout = 2s) {
    return test::run_until(
        io, [&] { return session->state() == s; }, timeout);
  }
};

}  // namespace

TEST_F(Session, LogsRawBytesFirstThenPublishesRecords) {
  make_device();
  make_session();
  ASSERT_TRUE(wait_state(DeviceState::opening));
  const std::string input = "\x07garbage\x01one\ntwo\nBAD\nthr";
  device->write(protocol::as_bytes(input));
  device->write(protocol::as_bytes("ee\n"));
  ASSERT_TRUE(test::run_until(
      io, [&] { return lines.size() == 3; }, 2s));
  EXPECT_EQ(lines, (std::vector<std::string>{"one", "two", "three"}));
  EXPECT_EQ(raw.rx, input + "ee\n");  // every byte, garbage included, in order
  EXPECT_EQ(session->state(), DeviceState::streaming);
  const auto st = session->status();
  EXPECT_EQ(st.bytes_in, input.size() + 3);
  EXPECT_EQ(st.frames, 4u);
  EXPECT_EQ(st.records, 3u + 0u);
  EXPECT_EQ(st.decode_errors, 1u);
  EXPECT_GT(st.skipped_bytes, 0u);
  ASSERT_TRUE(st.last_frame_age_s.has_value());
  EXPECT_LT(*st.last_frame_age_s, 2.0);
  // Both clocks, stamped in the read handler.
  const auto now = drivers::now();
  for (const auto& t : raw.rx_times) {
    EXPECT_LE(t.steady_ns, now.steady_ns);
    EXPECT_GT(t.steady_ns, now.steady_ns - 5'000'000'000LL);
    EXPECT_LE(t.utc_ns, now.utc_ns);
    EXPECT_GT(t.utc_ns, now.utc_ns - 5'000'000'000LL);
  }
}

TEST_F(Session, DriverRepliesAreSentAndLogged) {
  make_device();
  make_session();
  std::string at_device;
  device->on_receive(
      [&](protocol::Bytes b, protocol::RxTime) { at_device.append(protocol::as_chars(b)); });
  device->write(protocol::as_bytes("PING\n"));
  ASSERT_TRUE(test::run_until(
      io, [&] { return at_device == "PONG\n"; }, 2s))
      << at_device;
  EXPECT_EQ(raw.tx, "PONG\n");
  EXPECT_EQ(session->status().bytes_out, 5u);
}

TEST_F(Session, ForbiddenBytesAreRefusedAndCounted) {
  make_device();
  make_session();
  std::string at_device;
  device->on_receive(
      [&](protocol::Bytes b, protocol::RxTime) { at_device.append(protocol::as_chars(b)); });
  ASSERT_TRUE(test::run_until(
      io, [&] { return driver->context() != nullptr; }, 2s));
  EXPECT_FALSE(driver->context()->send(protocol::ByteVector{'T', 'H', 'R', 'U', 'S', 'T'}));
  EXPECT_TRUE(driver->context()->send(protocol::ByteVector{'O', 'U', 'T', '\n'}));
  ASSERT_TRUE(test::run_until(
      io, [&] { return at_device == "OUT\n"; }, 2s));
  EXPECT_EQ(session->status().writes_refused, 1u);
  EXPECT_EQ(raw.tx, "OUT\n");  // the refused bytes never reached the wire or the log
}

TEST_F(Session, UnplugAndReplugReopensWithinTwoSeconds) {
  make_device();
  make_session();
  device->write(protocol::as_bytes("a\n"));
  ASSERT_TRUE(wait_state(DeviceState::streaming));
  device->hangup();
  ASSERT_TRUE(wait_state(DeviceState::absent));
  // Keep it away for longer than the backoff cap, so the session is retrying at full interval.
  test::run_for(io, 700ms);
  EXPECT_EQ(session->state(), DeviceState::absent);
  ASSERT_FALSE(device->reappear());
  const auto back = std::chrono::steady_clock::now();
  ASSERT_TRUE(wait_state(DeviceState::opening, 2s));
  EXPECT_LT(std::chrono::steady_clock::now() - back, 2s);
  device->write(protocol::as_bytes("b\n"));
  ASSERT_TRUE(wait_state(DeviceState::streaming));
  EXPECT_EQ(lines, (std::vector<std::string>{"a", "b"}));
  const auto st = session->status();
  EXPECT_EQ(st.opens, 2u);
  EXPECT_EQ(st.reconnects, 1u);
  EXPECT_EQ(driver->opens, 2);
  // The state changes were published for the log and the API.
  EXPECT_NE(std::find(states.begin(), states.end(), DeviceState::absent), states.end());
}

TEST_F(Session, DeviceThatNeverAppearsStaysAbsentAndIsOpenedWhenItDoes) {
  make_session();
  ASSERT_TRUE(wait_state(DeviceState::absent));
  test::run_for(io, 800ms);
  EXPECT_EQ(session->state(), DeviceState::absent);
  EXPECT_NE(session->status().message.find("No such file"), std::string::npos)
      << session->status().message;
  EXPECT_EQ(session->status().opens, 0u);
  make_device();
  ASSERT_TRUE(wait_state(DeviceState::opening, 2s));
  device->write(protocol::as_bytes("late\n"));
  ASSERT_TRUE(test::run_until(
      io, [&] { return lines.size() == 1; }, 2s));
}

TEST_F(Session, SilenceIsDetectedAndEnds) {
  make_device();
  make_session(300ms);
  device->write(protocol::as_bytes("x\n"));
  ASSERT_TRUE(wait_state(DeviceState::streaming));
  ASSERT_TRUE(wait_state(DeviceState::silent, 2s));
  EXPECT_EQ(driver->silences, 1);
  device->write(protocol::as_bytes("y\n"));
  ASSERT_TRUE(wait_state(DeviceState::streaming));
}

TEST_F(Session, StopClosesAndIsIdempotent) {
  make_device();
  make_session();
  ASSERT_TRUE(wait_state(DeviceState::opening));
  session->stop();
  session->stop();
  EXPECT_EQ(session->state(), DeviceState::absent);
  session.reset();  // destruction with handlers still queued must be safe
  test::run_for(io, 50ms);
}
