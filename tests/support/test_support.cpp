#include "test_support.hpp"

#include <gtest/gtest.h>

#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cstdlib>
#include <fstream>
#include <optional>
#include <random>
#include <sstream>
#include <string_view>

#include <boost/asio/executor_work_guard.hpp>

#include "cavemap/sim/child_process.hpp"

namespace cavemap::test {

bool run_until(boost::asio::io_context& io, const std::function<bool()>& done,
               std::chrono::milliseconds timeout) {
  // The guard keeps run_for from returning at once when the loop has nothing queued, so this
  // waits on the loop (timers, I/O), not in a spin.
  auto guard = boost::asio::make_work_guard(io);
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  while (!done()) {
    const auto now = std::chrono::steady_clock::now();
    if (now >= deadline) return false;
    io.restart();
    io.run_for(std::min<std::chrono::steady_clock::duration>(std::chrono::milliseconds(10),
                                                             deadline - now));
  }
  return true;
}

void run_for(boost::asio::io_context& io, std::chrono::milliseconds duration) {
  auto guard = boost::asio::make_work_guard(io);
  io.restart();
  io.run_for(duration);
}

TempDir::TempDir() {
  const char* base = std::getenv("TMPDIR");
  std::random_device rd;
  for (;;) {
    path_ = std::filesystem::path(base != nullptr ? base : "/tmp") /
            ("cavemap-test-" + std::to_string(::getpid()) + "-" + std::to_string(rd()));
    if (std::filesystem::create_directory(path_)) break;
  }
}

TempDir::~TempDir() {
  std::error_code ec;
  std::filesystem::remove_all(path_, ec);
}

bool in_ci() {
  const char* ci = std::getenv("CI");
  return ci != nullptr && *ci != '\0' && std::string_view(ci) != "false";
}

std::filesystem::path bin_dir() {
  return CAVEMAP_TEST_BIN_DIR;
}
std::filesystem::path source_dir() {
  return CAVEMAP_TEST_SOURCE_DIR;
}

RefusingPort::RefusingPort() {
  fd_ = ::socket(AF_INET, SOCK_STREAM | SOCK_CLOEXEC, 0);
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  socklen_t len = sizeof a;
  if (fd_ >= 0 && ::bind(fd_, reinterpret_cast<sockaddr*>(&a), sizeof a) == 0 &&
      ::getsockname(fd_, reinterpret_cast<sockaddr*>(&a), &len) == 0) {
    port_ = ntohs(a.sin_port);
  }
  EXPECT_NE(port_, 0u) << "cannot bind a socket on 127.0.0.1";
}

RefusingPort::~RefusingPort() {
  if (fd_ >= 0) ::close(fd_);
}

unsigned recently_free_tcp_port() {
  RefusingPort held;
  return held.port();
}

int scan_graph_pairs_matched(const std::string& report) {
  const std::size_t at = report.find("scan graph: ");
  if (at == std::string::npos) return -1;
  const std::size_t comma = report.find(", ", at);
  if (comma == std::string::npos) return -1;
  return std::atoi(report.c_str() + comma + 2);
}

std::string read_file(const std::filesystem::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

std::string run_cavemap(const std::vector<std::string>& args, const std::filesystem::path& output,
                        int expect_rc) {
  std::vector<std::string> argv = {(bin_dir() / "cavemap").string()};
  argv.insert(argv.end(), args.begin(), args.end());
  auto c = sim::ChildProcess::spawn(argv, {}, output);
  EXPECT_TRUE(c);
  if (!c) return {};
  const auto rc = c->wait_for(std::chrono::seconds(60));
  const std::string out = read_file(output);
  EXPECT_EQ(rc, std::optional<int>(expect_rc)) << out;
  return out;
}

}  // namespace cavemap::test
