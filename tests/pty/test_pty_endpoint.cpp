// The simulated device's pty: pacing at the configured baud rate, and disappearing and
// reappearing at the same path.

#include <gtest/gtest.h>

#include <filesystem>

#include "cavemap/drivers/clock.hpp"
#include "cavemap/drivers/serial_transport.hpp"
#include "cavemap/sim/pty_endpoint.hpp"
#include "test_support.hpp"

using namespace cavemap;
using namespace std::chrono_literals;

namespace {

// Writes `bytes` bytes into a fresh endpoint paced at `baud` and reads them on the host side.
// Returns the seconds from the write to the last byte's receive time (at least the time on the
// wire), or a negative number if they did not all arrive within 10 s.
double paced_transfer_s(unsigned baud, std::size_t bytes) {
  boost::asio::io_context io;
  test::TempDir dir;
  auto d = sim::PtyEndpoint::create(io, {dir / "dev", baud, 1 << 20});
  EXPECT_TRUE(d);
  if (!d) return -1.0;
  drivers::SerialSettings s;
  s.path = (dir / "dev").string();
  auto host = drivers::SerialTransport::open(io, s);
  EXPECT_TRUE(host);
  if (!host) return -1.0;
  std::size_t got = 0;
  std::int64_t last = 0;
  (*host)->start({nullptr,
                  [&](protocol::Bytes b, protocol::RxTime t) {
                    got += b.size();
                    last = t.steady_ns;
                  },
                  nullptr});
  const std::int64_t written = drivers::now().steady_ns;
  (*d)->write(protocol::ByteVector(bytes, 0xA5));
  if (!test::run_until(
          io, [&] { return got == bytes; }, 10s)) {
    return -1.0;
  }
  return static_cast<double>(last - written) * 1e-9;
}

}  // namespace

// The pacing is the behaviour, so its durations are asserted, but only in ways a loaded
// machine cannot break: a lower bound (load makes a transfer slower, never faster than the
// line), and the ratio to a baseline measured in the same run (the same bytes at twice the
// baud rate take about half as long; load adds to both).
TEST(PtyEndpoint, WritesArePacedAtTheBaudRate) {
  // 1000 bytes at 1920 bytes/s (19200 baud, 10 bits a byte) take 0.52 s on the wire, at
  // 38400 baud 0.26 s. The ratio holds while what load adds stays below 0.6 s.
  const double slow = paced_transfer_s(19200, 1000);
  const double fast = paced_transfer_s(38400, 1000);
  ASSERT_GT(slow, 0.0) << "not all bytes arrived";
  ASSERT_GT(fast, 0.0) << "not all bytes arrived";
  EXPECT_GT(slow, 0.5) << "faster than 19200 baud";
  EXPECT_GT(fast, 0.25) << "faster than 38400 baud";
  EXPECT_GT(slow / fast, 1.3) << slow << " s at 19200 baud against " << fast
                              << " s at 38400: the rate does not follow the baud rate";
}

TEST(PtyEndpoint, HangupRemovesTheLinkAndReappearRestoresIt) {
  boost::asio::io_context io;
  test::TempDir dir;
  auto d = sim::PtyEndpoint::create(io, {dir / "gps", 0, 1024});
  ASSERT_TRUE(d);
  auto& dev = **d;
  EXPECT_TRUE(std::filesystem::is_symlink(dir / "gps"));
  EXPECT_EQ(dev.path(), (dir / "gps").string());
  const std::string first = dev.slave_name();
  dev.hangup();
  EXPECT_FALSE(dev.connected());
  EXPECT_FALSE(std::filesystem::exists(std::filesystem::symlink_status(dir / "gps")));
  ASSERT_FALSE(dev.reappear());
  EXPECT_TRUE(dev.connected());
  EXPECT_EQ(std::filesystem::read_symlink(dir / "gps").string(), dev.slave_name());
  (void)first;
}

TEST(PtyEndpoint, BacklogIsBoundedWhenNobodyReads) {
  boost::asio::io_context io;
  test::TempDir dir;
  auto d = sim::PtyEndpoint::create(io, {dir / "rov", 0, 4096});
  ASSERT_TRUE(d);
  // Nobody opens the slave: the kernel buffer fills, then the backlog, then bytes drop.
  for (int i = 0; i < 64; ++i) {
    (*d)->write(protocol::ByteVector(4096, 0x11));
    test::run_for(io, 1ms);
  }
  EXPECT_LE((*d)->backlog(), 4096u);
  EXPECT_GT((*d)->bytes_dropped(), 0u);
  EXPECT_EQ((*d)->bytes_dropped() + (*d)->bytes_written() + (*d)->backlog(), 64u * 4096u);
}
