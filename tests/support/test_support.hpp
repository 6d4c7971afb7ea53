#pragma once
// Shared test helpers: event-loop waits with deadlines (never fixed sleeps), temporary
// directories, paths of built binaries and of the source tree.

#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include <boost/asio/io_context.hpp>

namespace cavemap::test {

// Whether this build runs under AddressSanitizer (g++ says so with a macro, clang with
// __has_feature): an instrumented daemon is several times slower, and a few end-to-end tests
// run their survey slower or with less work in it.
#if defined(__SANITIZE_ADDRESS__)
inline constexpr bool kAddressSanitized = true;
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
inline constexpr bool kAddressSanitized = true;
#else
inline constexpr bool kAddressSanitized = false;
#endif
#else
inline constexpr bool kAddressSanitized = false;
#endif

// Runs the loop until `done()` holds or `timeout` passes; returns whether it held.
bool run_until(boost::asio::io_context& io, const std::function<bool()>& done,
               std::chrono::milliseconds timeout);

// Runs the loop for `duration` (for asserting that something does NOT happen).
void run_for(boost::asio::io_context& io, std::chrono::milliseconds duration);

// A fresh directory under $TMPDIR, removed with everything in it at scope exit.
class TempDir {
 public:
  TempDir();
  ~TempDir();
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;
  [[nodiscard]] const std::filesystem::path& path() const { return path_; }
  [[nodiscard]] std::filesystem::path operator/(const std::string& name) const {
    return path_ / name;
  }

 private:
  std::filesystem::path path_;
};

// Whether this is a CI run: CI set to anything but "" or "false" (.ci/run sets CI=true). There
// a test that cannot run because the machine lacks something set-up should have installed
// fails instead of skipping, so that a green CI run never hides a missing package.
[[nodiscard]] bool in_ci();

// Directory of the built executables (cavemapd, cavemap), from CMake.
[[nodiscard]] std::filesystem::path bin_dir();
// The project's source tree, from CMake (for reference files and the sample config).
[[nodiscard]] std::filesystem::path source_dir();

// A port on 127.0.0.1 that refuses connections for as long as this object lives: bound by
// this process and never listened on, so no other process can take it meanwhile (for testing
// "no daemon there" without guessing a free port).
class RefusingPort {
 public:
  RefusingPort();
  ~RefusingPort();
  RefusingPort(const RefusingPort&) = delete;
  RefusingPort& operator=(const RefusingPort&) = delete;
  [[nodiscard]] unsigned port() const { return port_; }

 private:
  int fd_ = -1;
  unsigned port_ = 0;
};

// A port the kernel just gave out and took back, for programs (gpsd) that cannot be told to
// take any free port and say which, as cavemapd can. Another process may take it meanwhile:
// the caller checks that the program answers there and tries again if not.
[[nodiscard]] unsigned recently_free_tcp_port();

// Reads a whole file; empty if missing.
[[nodiscard]] std::string read_file(const std::filesystem::path& p);

// The pairs the scan graph matched in the first run `cavemap map --localise` reported ("scan
// graph: N scans, M pairs matched ..."); -1 when it reported none.
[[nodiscard]] int scan_graph_pairs_matched(const std::string& report);

// Runs the built `cavemap` with `args`, its stdout and stderr into `output`, and returns what
// it printed; a test failure if it does not exit with `expect_rc` within 60 s.
std::string run_cavemap(const std::vector<std::string>& args, const std::filesystem::path& output,
                        int expect_rc = 0);

}  // namespace cavemap::test

// In a test body or SetUp: when `ready` is false, skip with `why` (which must name what is
// missing and where it comes from), or, in CI, fail with it (docs/testing.md, "Skips").
#define CAVEMAP_REQUIRE_SETUP(ready, why)                                                   \
  do {                                                                                      \
    if (!(ready)) {                                                                         \
      if (::cavemap::test::in_ci()) {                                                       \
        FAIL() << "CI=" << std::getenv("CI") << ": a missing set-up is a failure: " << why; \
      } else {                                                                              \
        GTEST_SKIP() << why;                                                                \
      }                                                                                     \
    }                                                                                       \
  } while (false)
