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

TEST(SystemdNotify, ReadyWatchdogStatusAndStopping) {
  test::DaemonProcess d;
  NotifySocket sock((d.dir() / "notify").string());
  ASSERT_GE(sock.fd, 0);
  // 400 ms watchdog: the daemon must ping every 200 ms.
  ASSERT_TRUE(d.start({{"status_interval_ms", 300}}, {},
                      {"NOTIFY_SOCKET=" + sock.path, "WATCHDOG_USEC=400000"}))
      << d.error();

  auto first = sock.receive(10s);
  ASSERT_TRUE(first) << d.output();
  EXPECT_EQ(first->rfind("READY=1", 0), 0u) << *first;
  EXPECT_NE(first->find("STATUS="), std::string::npos) << *first;

  std::vector<std::chrono::steady_clock::time_point> pings;
  int status_updates = 0;
  const auto until = std::chrono::steady_clock::now() + 1500ms;
  while (std::chrono::steady_clock::now() < until) {
    auto m = sock.receive(500ms);
    if (!m) continue;
    if (*m == "WATCHDOG=1") pings.push_back(std::chrono::steady_clock::now());
    if (m->rfind("STATUS=", 0) == 0) ++status_updates;
  }
  ASSERT_GE(pings.size(), 5u) << "expected a ping every ~200 ms for 1.5 s";
  for (std::size_t i = 1; i < pings.size(); ++i) {
    // Never as late as the full interval: the loop pings at half of it.
    EXPECT_LT(pings[i] - pings[i - 1], 350ms) << "gap before ping " << i;
  }
  EXPECT_GE(status_updates, 3);

  ASSERT_TRUE(d.process().signal(SIGTERM));
  bool stopping = false;
  for (int i = 0; i < 50 && !stopping; ++i) {
    auto m = sock.receive(200ms);
    stopping = m && *m == "STOPPING=1";
  }
  EXPECT_TRUE(stopping);
  EXPECT_EQ(d.process().wait_for(3s), std::optional<int>(0));
}

TEST(SystemdNotify, NoWatchdogWithoutWatchdogUsec) {
  test::DaemonProcess d;
  NotifySocket sock((d.dir() / "notify").string());
  ASSERT_GE(sock.fd, 0);
  ASSERT_TRUE(d.start({{"status_interval_ms", 60000}}, {}, {"NOTIFY_SOCKET=" + sock.path}));
  auto first = sock.receive(10s);
  ASSERT_TRUE(first);
  EXPECT_EQ(first->rfind("READY=1", 0), 0u);
  // Nothing more for a while: no watchdog was asked for.
  auto next = sock.receive(700ms);
  EXPECT_FALSE(next.has_value()) << *next;
  EXPECT_TRUE(d.stop().has_value());
}
