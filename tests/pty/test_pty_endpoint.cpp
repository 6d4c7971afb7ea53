// The simulated device's pty: pacing at the configured baud rate, and disappearing and
// reappearing at the same path.

#include <gtest/gtest.h>

#include <filesystem>

#include "cavemap/drivers/serial_transport.hpp"
#include "cavemap/sim/pty_endpoint.hpp"
#include "test_support.hpp"

using namespace cavemap;
using namespace std::chrono_literals;

TEST(PtyEndpoint, WritesArePacedAtTheBaudRate) {
  boost::asio::io_context io;
  test::TempDir dir;
  auto d = sim::PtyEndpoint::create(io, {dir / "dev", 19200, 1 << 20});
  ASSERT_TRUE(d);
  drivers::SerialSettings s;
  s.path = (dir / "dev").string();
  auto host = drivers::SerialTransport::open(io, s);
  ASSERT_TRUE(host);
  std::size_t got = 0;
  std::int64_t first = 0, last = 0;
  (*host)->start({nullptr,
                  [&](protocol::Bytes b, protocol::RxTime t) {
                    if (got == 0) first = t.steady_ns;
                    got += b.size();
                    last = t.steady_ns;
                  },
                  nullptr});
  const protocol::ByteVector block(1000, 0xA5);
  const auto start = std::chrono::steady_clock::now();
  (*d)->write(block);
  ASSERT_TRUE(test::run_until(
      io, [&] { return got == block.size(); }, 3s));
  const double elapsed =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  // 1000 bytes at 1920 bytes/s take 0.52 s on the wire.
  EXPECT_GT(elapsed, 0.45);
  EXPECT_LT(elapsed, 1.2);
  EXPECT_GT(static_cast<double>(last - first) * 1e-9, 0.4);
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
