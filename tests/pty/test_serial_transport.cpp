// SerialTransport over a pseudo-terminal: bytes both ways, back-pressure, hang-up.

#include <gtest/gtest.h>

#include <string>

#include "cavemap/drivers/serial_transport.hpp"
#include "cavemap/sim/pty_endpoint.hpp"
#include "test_support.hpp"

using namespace cavemap;
using namespace std::chrono_literals;

namespace {

struct Fixture : testing::Test {
  boost::asio::io_context io;
  test::TempDir dir;
  std::unique_ptr<sim::PtyEndpoint> device;
  std::shared_ptr<drivers::SerialTransport> host;
  std::string received;
  std::error_code error;
  bool opened = false;

  void SetUp() override {
    auto d = sim::PtyEndpoint::create(io, {dir / "dev", 0, 1 << 20});
    ASSERT_TRUE(d) << d.error().message();
    device = std::move(*d);
  }

  void open_host(std::size_t max_queue = 64 * 1024) {
    drivers::SerialSettings s;
    s.path = (dir / "dev").string();
    s.max_queued_bytes = max_queue;
    auto t = drivers::SerialTransport::open(io, s);
    ASSERT_TRUE(t) << t.error().message();
    host = *t;
    host->start(
        {[this] { opened = true; },
         [this](protocol::Bytes b, protocol::RxTime) { received.append(protocol::as_chars(b)); },
         [this](std::error_code ec, const std::string&) { error = ec; }});
  }
};

}  // namespace

TEST_F(Fixture, BytesInAndOut) {
  open_host();
  std::string at_device;
  device->on_receive(
      [&](protocol::Bytes b, protocol::RxTime) { at_device.append(protocol::as_chars(b)); });
  ASSERT_TRUE(test::run_until(
      io, [&] { return opened; }, 2s));
  device->write(protocol::as_bytes("hello host"));
  ASSERT_TRUE(host->send(protocol::ByteVector{'h', 'i'}));
  ASSERT_TRUE(test::run_until(
      io, [&] { return received == "hello host" && at_device == "hi"; }, 2s))
      << "received '" << received << "', device got '" << at_device << "'";
  EXPECT_EQ(host->stats().bytes_out, 2u);
  EXPECT_EQ(host->describe(), "serial:" + (dir / "dev").string() + "@115200 8N1");
}

TEST_F(Fixture, AllBytesArriveInOrderAcrossManyChunks) {
  open_host();
  std::string sent;
  for (int i = 0; i < 2000; ++i) sent += static_cast<char>(i % 251);
  device->write(protocol::as_bytes(sent));
  ASSERT_TRUE(test::run_until(
      io, [&] { return received.size() >= sent.size(); }, 3s));
  EXPECT_EQ(received, sent);  // raw mode: no byte translated, none lost
}

TEST_F(Fixture, WriteQueueIsBoundedUnderBackPressure) {
  // The device stops reading: the kernel's pty buffer fills, then our queue; further sends are
  // refused and counted, and the event loop never blocks. When the device reads again, every
  // accepted byte arrives.
  open_host(/*max_queue=*/16 * 1024);
  ASSERT_TRUE(test::run_until(
      io, [&] { return opened; }, 2s));
  device->set_reading(false);
  int refused = 0;
  std::size_t accepted = 0;
  for (int i = 0; i < 4000 && refused < 3; ++i) {
    if (host->send(protocol::ByteVector(1024, 0x55))) {
      accepted += 1024;
    } else {
      ++refused;
    }
    test::run_for(io, 1ms);
  }
  ASSERT_EQ(refused, 3) << "the queue never filled";
  const auto st = host->stats();
  EXPECT_EQ(st.writes_dropped, 3u);
  EXPECT_EQ(st.bytes_dropped, 3u * 1024u);
  EXPECT_LE(st.queued_bytes, 16u * 1024u);
  EXPECT_GT(st.queued_bytes, 0u);
  device->set_reading(true);
  ASSERT_TRUE(test::run_until(
      io, [&] { return device->bytes_received() == accepted; }, 3s))
      << device->bytes_received() << " of " << accepted;
  EXPECT_EQ(host->stats().queued_bytes, 0u);
  EXPECT_EQ(host->stats().bytes_out, accepted);
}

TEST_F(Fixture, HangupIsReportedAsAnError) {
  open_host();
  ASSERT_TRUE(test::run_until(
      io, [&] { return opened; }, 2s));
  device->hangup();
  ASSERT_TRUE(test::run_until(
      io, [&] { return bool(error); }, 2s));
  EXPECT_TRUE(error == std::error_code(EIO, std::generic_category()) ||
              error == drivers::make_error_code(drivers::LinkErrc::end_of_file))
      << error.message();
  EXPECT_FALSE(host->send({1, 2, 3}));  // closed: sends are refused
}

TEST(SerialTransport, MissingPathIsENOENT) {
  boost::asio::io_context io;
  drivers::SerialSettings s;
  s.path = "/nonexistent/cavemap-tty";
  auto t = drivers::SerialTransport::open(io, s);
  ASSERT_FALSE(t);
  EXPECT_EQ(t.error().value(), ENOENT);
}

TEST(SerialTransport, SetBaudRejectsUnsupportedRates) {
  boost::asio::io_context io;
  test::TempDir dir;
  auto d = sim::PtyEndpoint::create(io, {dir / "dev", 0, 1024});
  ASSERT_TRUE(d);
  drivers::SerialSettings s;
  s.path = (dir / "dev").string();
  auto t = drivers::SerialTransport::open(io, s);
  ASSERT_TRUE(t);
  EXPECT_FALSE((*t)->set_baud(9600));
  EXPECT_TRUE((*t)->set_baud(115201));
  EXPECT_EQ((*t)->describe(), "serial:" + s.path + "@9600 8N1");
}
