// cavemapd under a fake systemd: NOTIFY_SOCKET points at a datagram socket of the test's own,
// and the daemon must say READY, ping WATCHDOG at half the interval from its event loop, report
// STATUS, and say STOPPING on SIGTERM (sd_notify(3)).

#include <gtest/gtest.h>
#include <poll.h>
#include <signal.h>
#include <sys/socket.h>
#include <sys/un.h>
#include <unistd.h>

#include <chrono>
#include <string>
#include <vector>

#include "daemon_process.hpp"

using namespace cavemap;
using namespace std::chrono_literals;

namespace {

struct NotifySocket {
  int fd = -1;
  std::string path;
  explicit NotifySocket(std::string p) : path(std::move(p)) {
    fd = ::socket(AF_UNIX, SOCK_DGRAM | SOCK_CLOEXEC, 0);
    sockaddr_un a{};
    a.sun_family = AF_UNIX;
    path.copy(a.sun_path, sizeof a.sun_path - 1);
    if (::bind(fd, reinterpret_cast<sockaddr*>(&a), sizeof a) != 0) {
      ::close(fd);
      fd = -1;
    }
  }
  ~NotifySocket() {
    if (fd >= 0) ::close(fd);
  }
  // Next datagram within the timeout.
  std::optional<std::string> receive(std::chrono::milliseconds timeout) {
    pollfd p{fd, POLLIN, 0};
    if (::poll(&p, 1, static_cast<int>(timeout.count())) <= 0) return std::nullopt;
    char buf[4096];
    const ssize_t n = ::recv(fd, buf, sizeof buf, 0);
    if (n <= 0) return std::nullopt;
    return std::string(buf, static_cast<std::size_t>(n));
  }
};

}  // namespace

// The watchdog's period is the behaviour, so it is measured, but against a clock of the same
// loop: the STATUS timer (status_interval_ms) runs on it too, and a loaded machine delays both.
// With a 1 s watchdog the daemon must ping every 0.5 s: over four 1 s STATUS intervals that is
// eight pings (a daemon pinging at the full interval sends four), and no interval between two
// STATUS updates may pass without one (systemd kills a daemon silent for the full interval).
TEST(SystemdNotify, ReadyWatchdogStatusAndStopping) {
  test::DaemonProcess d;
  NotifySocket sock((d.dir() / "notify").string());
  ASSERT_GE(sock.fd, 0);
  ASSERT_TRUE(d.start({{"status_interval_ms", 1000}}, {},
                      {"NOTIFY_SOCKET=" + sock.path, "WATCHDOG_USEC=1000000"}))
      << d.error();

  auto first = sock.receive(10s);
  ASSERT_TRUE(first) << d.output();
  EXPECT_EQ(first->rfind("READY=1", 0), 0u) << *first;
  EXPECT_NE(first->find("STATUS="), std::string::npos) << *first;

  // Pings counted between consecutive STATUS updates, for the first five updates.
  std::vector<int> pings_between;
  int pings = 0;
  const auto deadline = std::chrono::steady_clock::now() + 30s;
  while (pings_between.size() < 5 && std::chrono::steady_clock::now() < deadline) {
    auto m = sock.receive(2s);
    if (!m) continue;
    if (*m == "WATCHDOG=1") ++pings;
    if (m->rfind("STATUS=", 0) == 0) {
      pings_between.push_back(pings);
      pings = 0;
    }
  }
  ASSERT_EQ(pings_between.size(), 5u) << "fewer than five STATUS updates in 30 s";
  int total = 0;
  std::string counts;
  for (std::size_t i = 1; i < pings_between.size(); ++i) {  // [0]: from READY, not a full one
    total += pings_between[i];
    counts += " " + std::to_string(pings_between[i]);
    EXPECT_GE(pings_between[i], 1) << "a STATUS interval without a watchdog ping:" << counts;
  }
  EXPECT_GE(total, 6) << "pings per 1 s STATUS interval:" << counts
                      << " (at half of a 1 s watchdog: 2 each)";

  ASSERT_TRUE(d.process().signal(SIGTERM));
  bool stopping = false;
  for (int i = 0; i < 50 && !stopping; ++i) {
    auto m = sock.receive(200ms);
    stopping = m && *m == "STOPPING=1";
  }
  EXPECT_TRUE(stopping);
  EXPECT_EQ(d.process().wait_for(10s), std::optional<int>(0));
}

// No watchdog asked for, none sent: with STATUS every 100 ms, three updates come and go (in
// that order, whatever the machine's load) with no WATCHDOG=1 among them.
TEST(SystemdNotify, NoWatchdogWithoutWatchdogUsec) {
  test::DaemonProcess d;
  NotifySocket sock((d.dir() / "notify").string());
  ASSERT_GE(sock.fd, 0);
  ASSERT_TRUE(d.start({{"status_interval_ms", 100}}, {}, {"NOTIFY_SOCKET=" + sock.path}));
  auto first = sock.receive(10s);
  ASSERT_TRUE(first);
  EXPECT_EQ(first->rfind("READY=1", 0), 0u);
  int statuses = 0;
  const auto deadline = std::chrono::steady_clock::now() + 30s;
  while (statuses < 3 && std::chrono::steady_clock::now() < deadline) {
    auto m = sock.receive(2s);
    if (!m) continue;
    EXPECT_NE(*m, "WATCHDOG=1");
    if (m->rfind("STATUS=", 0) == 0) ++statuses;
  }
  EXPECT_EQ(statuses, 3);
  EXPECT_EQ(d.stop(), std::optional<int>(0)) << d.output();
}
