// The acquisition log end to end, with the built cavemapd and cavemap as black boxes:
//  - the round trip: bytes through ptys into a daemon, into its log, out through
//    `cavemap replay` into a second daemon, compared byte for byte per device, with the
//    timing kept within 1 ms at speed 1 (or, on a busy machine, within twice what a probe
//    stream into the same daemon showed at the same moments);
//  - kill -9 during heavy writing: everything but the last flush is in the file (measured
//    against the flush cadence and the read path's delay in the same run), which reads as it
//    is and `cavemap log recover` completes;
//  - a disk that fills while streaming (a small private tmpfs): acquisition and the API go on,
//    STATUS says so loudly, logging resumes when space returns.
// @mcap/core reads every file written here, recovered ones included.

#include <gtest/gtest.h>

#include <pthread.h>
#include <sched.h>
#include <signal.h>
#include <sys/mount.h>
#include <unistd.h>

#include <algorithm>
#include <fstream>
#include <map>
#include <random>
#include <set>
#include <thread>

#include <fmt/format.h>
#include <fmt/ranges.h>

#include "cavemap/protocol/acqlog/channel_layout.hpp"
#include "cavemap/protocol/acqlog/mcap_writer.hpp"
#include "cavemap/sim/child_process.hpp"
#include "cavemap/sim/daemon_port.hpp"
#include "cavemap/sim/pty_endpoint.hpp"
#include "daemon_process.hpp"
#include "mcap_check.hpp"
#include "test_support.hpp"

using namespace cavemap;
using namespace std::chrono_literals;
namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

namespace {

nlohmann::json raw_device(const fs::path& path) {
  return {{"driver", "raw"}, {"path", path.string()}, {"baud", 115200}, {"reopen_max_ms", 100}};
}

// Waits (running `io` meanwhile) until the daemon's STATUS satisfies `pred`.
std::optional<nlohmann::json> wait_status(boost::asio::io_context& io, test::ApiTestClient& api,
                                          const std::function<bool(const nlohmann::json&)>& pred,
                                          std::chrono::milliseconds timeout) {
  std::optional<nlohmann::json> last;
  const auto deadline = Clock::now() + timeout;
  while (Clock::now() < deadline) {
    last = api.request({{"cmd", "status"}}, "STATUS");
    if (last && pred(*last)) return last;
    test::run_for(io, 50ms);
  }
  return std::nullopt;
}

bool all_devices_open(const nlohmann::json& status) {
  for (const auto& d : status["devices"]) {
    if (d["state"] == "absent") return false;
  }
  return !status["devices"].empty();
}

protocol::ByteVector random_bytes(std::mt19937& rng, std::size_t n) {
  protocol::ByteVector v(n);
  for (auto& b : v) b = static_cast<std::uint8_t>(rng());
  return v;
}

// How far one stream's per-byte times stray from another's, each byte's delay measured
// against the median delay (so a constant offset, the replay's start, does not count).
struct TimingError {
  double p50_ms = 0.0, p90_ms = 0.0, p99_ms = 0.0, max_ms = 0.0;
  double within_1ms = 0.0;  // fraction
};
TimingError timing_error(const std::vector<std::int64_t>& from,
                         const std::vector<std::int64_t>& to) {
  std::vector<std::int64_t> delay(from.size());
  for (std::size_t i = 0; i < from.size(); ++i) delay[i] = to[i] - from[i];
  std::vector<std::int64_t> sorted = delay;
  std::nth_element(sorted.begin(), sorted.begin() + static_cast<std::ptrdiff_t>(sorted.size() / 2),
                   sorted.end());
  const std::int64_t typical = sorted[sorted.size() / 2];
  std::vector<std::int64_t> err(delay.size());
  for (std::size_t i = 0; i < delay.size(); ++i) err[i] = std::abs(delay[i] - typical);
  std::sort(err.begin(), err.end());
  TimingError t;
  t.p50_ms = static_cast<double>(err[err.size() / 2]) / 1e6;
  t.p90_ms = static_cast<double>(err[err.size() * 9 / 10]) / 1e6;
  t.p99_ms = static_cast<double>(err[err.size() * 99 / 100]) / 1e6;
  t.max_ms = static_cast<double>(err.back()) / 1e6;
  t.within_1ms =
      static_cast<double>(std::upper_bound(err.begin(), err.end(), 1'000'000) - err.begin()) /
      static_cast<double>(err.size());
  return t;
}

// Per byte of a device's stream, its monotonic receive time.
std::vector<std::int64_t> byte_times(const std::vector<test::LoggedPiece>& pieces) {
  std::vector<std::int64_t> t;
  for (const auto& p : pieces)
    t.insert(t.end(), p.bytes.size(), static_cast<std::int64_t>(p.mono_ns));
  return t;
}

// The calling thread at the real-time priority `cavemap replay --realtime` takes (SCHED_FIFO
// 10), back to normal at end() or when it goes out of scope.
class RealTimeScope {
 public:
  explicit RealTimeScope(bool on) {
    if (!on) return;
    sched_param p{};
    p.sched_priority = 10;
    raised_ = ::pthread_setschedparam(::pthread_self(), SCHED_FIFO, &p) == 0;
  }
  ~RealTimeScope() { end(); }
  RealTimeScope(const RealTimeScope&) = delete;
  RealTimeScope& operator=(const RealTimeScope&) = delete;
  void end() {
    if (!raised_) return;
    sched_param p{};
    ::pthread_setschedparam(::pthread_self(), SCHED_OTHER, &p);
    raised_ = false;
  }

 private:
  bool raised_ = false;
};

}  // namespace

TEST(AcquisitionLogE2E, RoundTripThroughReplayIsByteExactAndKeepsTheTiming) {
  test::TempDir dir;
  boost::asio::io_context io;
  fs::create_directories(dir / "in");
  auto sonar = sim::PtyEndpoint::create(io, {dir / "in/sonar", 0, 1 << 20});
  auto gps = sim::PtyEndpoint::create(io, {dir / "in/gps", 0, 1 << 20});
  ASSERT_TRUE(sonar && gps);

  test::DaemonProcess a;
  ASSERT_TRUE(
      a.start({{"devices",
                {{"sonar", raw_device(dir / "in/sonar")}, {"gps", raw_device(dir / "in/gps")}}}}))
      << a.error();
  auto api = a.connect();
  ASSERT_TRUE(api) << a.output();
  ASSERT_TRUE(wait_status(io, *api, all_devices_open, 10s)) << a.output();

  // Three seconds of traffic: the sonar in bursts of random size and spacing, the GPS a
  // sentence every 100 ms.
  std::mt19937 rng(42);
  protocol::ByteVector sent_sonar, sent_gps;
  auto next_sonar = Clock::now(), next_gps = Clock::now();
  const auto end = Clock::now() + 3s;
  while (Clock::now() < end) {
    const auto now = Clock::now();
    if (now >= next_sonar) {
      const auto b = random_bytes(rng, 1 + rng() % 300);
      (*sonar)->write(b);
      sent_sonar.insert(sent_sonar.end(), b.begin(), b.end());
      next_sonar = now + std::chrono::milliseconds(3 + rng() % 40);
    }
    if (now >= next_gps) {
      const std::string line = "$GPGGA,031919.00,3747.0873,S,17518.8937,E,1,08,1.1,59.9,M,,,,*" +
                               std::to_string(rng() % 100) + "\r\n";
      (*gps)->write(protocol::as_bytes(line));
      sent_gps.insert(sent_gps.end(), line.begin(), line.end());
      next_gps = now + 100ms;
    }
    test::run_for(io, 1ms);
  }
  ASSERT_TRUE(test::run_until(
      io, [&] { return (*sonar)->backlog() == 0 && (*gps)->backlog() == 0; }, 5s));
  // Everything written is read and logged before the daemon stops.
  ASSERT_TRUE(wait_status(
      io, *api,
      [&](const nlohmann::json& s) {
        std::uint64_t in = 0;
        for (const auto& d : s["devices"]) in += d["bytes_in"].get<std::uint64_t>();
        return in == sent_sonar.size() + sent_gps.size();
      },
      5s));
  const auto status = api->request({{"cmd", "status"}}, "STATUS");
  ASSERT_TRUE(status);
  EXPECT_EQ((*status)["log"]["state"], "recording") << status->dump();
  EXPECT_TRUE((*status)["log"]["fault"].is_null());
  EXPECT_EQ(a.stop(), std::optional<int>(0));

  const auto files_a = test::log_files(a.state_dir() / "logs");
  ASSERT_EQ(files_a.size(), 1u);
  const test::LogContents log_a = test::read_log(files_a[0]);
  EXPECT_TRUE(log_a.scan.complete);
  EXPECT_EQ(log_a.concatenated("/sonar/rx"), sent_sonar);
  EXPECT_EQ(log_a.concatenated("/gps/rx"), sent_gps);
  EXPECT_TRUE(log_a.topics.count("/sonar/tx") == 0);  // the raw driver sends nothing

  // Replay it into a second, unmodified daemon. Both it and the replay run at a real-time
  // priority when the machine allows (chrt, root in CI): the timing compared is the daemon's
  // read time, and a two-core machine shared by many builds otherwise delays reads by tens of
  // milliseconds, whatever the replay does.
  const fs::path b_dir = dir / "b";
  fs::create_directories(b_dir / "state");
  // Daemon B also reads a probe: a pty this test feeds while the replay plays, so that the
  // same path (a process writing a pty, daemon B reading it) is timed at the same moments as
  // the replay. Its timing error is the baseline the replay's is judged against.
  auto probe = sim::PtyEndpoint::create(io, {dir / "probe", 0, 1 << 20});
  ASSERT_TRUE(probe);
  std::ofstream(b_dir / "cavemapd.json") << nlohmann::json{
      {"devices",
       {{"sonar", raw_device(dir / "replay/sonar")},
        {"gps", raw_device(dir / "replay/gps")},
        {"rov", raw_device(dir / "probe")}}}}.dump();  // the probe, in a free device role
  std::vector<std::string> b_argv = {(test::bin_dir() / "cavemapd").string(),
                                     "--config",
                                     (b_dir / "cavemapd.json").string(),
                                     "--state-dir",
                                     (b_dir / "state").string(),
                                     "--api-port",
                                     "0",
                                     "--http-port",
                                     "0"};
  const bool realtime = ::geteuid() == 0 && fs::exists("/usr/bin/chrt");
  if (realtime) b_argv.insert(b_argv.begin(), {"/usr/bin/chrt", "-f", "10"});
  auto b = sim::ChildProcess::spawn(b_argv, {}, b_dir / "cavemapd.log");
  ASSERT_TRUE(b) << b.error();
  const auto b_port = sim::wait_for_api_port(*b, b_dir / "state", 10s);
  ASSERT_TRUE(b_port) << b_port.error() << "\n" << test::read_file(b_dir / "cavemapd.log");
  auto b_api = test::ApiTestClient::connect(*b_port, 10s);
  ASSERT_TRUE(b_api) << test::read_file(b_dir / "cavemapd.log");
  ASSERT_TRUE(b_api->read_json());  // greeting
  const auto probe_in = [](const nlohmann::json& st) -> std::optional<std::uint64_t> {
    for (const auto& dev : st["devices"]) {
      if (dev["name"] == "rov" && dev["state"] != "absent") return dev["bytes_in"];
    }
    return std::nullopt;
  };
  ASSERT_TRUE(wait_status(
      io, *b_api, [&](const nlohmann::json& st) { return probe_in(st).has_value(); }, 10s))
      << test::read_file(b_dir / "cavemapd.log");
  const fs::path replay_out = dir / "replay.out";
  std::vector<std::string> replay_argv = {(test::bin_dir() / "cavemap").string(),
                                          "replay",
                                          files_a[0].string(),
                                          "--pty-dir",
                                          (dir / "replay").string(),
                                          "--start-after",
                                          "1.5",
                                          "--linger",
                                          "0.5"};
  if (realtime) replay_argv.push_back("--realtime");
  auto replay = sim::ChildProcess::spawn(replay_argv, {}, replay_out);
  ASSERT_TRUE(replay);
  std::mt19937 probe_rng(7);
  protocol::ByteVector sent_probe;
  // Per probe byte, the moment it was meant to be handed to the pty. Like the replay, the probe
  // sleeps until a planned moment and then writes, at the replay's priority, so its error holds
  // the same wake-up lateness the replay suffers on a busy machine, not only the pty-to-daemon
  // path.
  RealTimeScope probe_priority(realtime);
  std::vector<std::int64_t> planned_probe;
  std::optional<int> replay_rc;
  const auto replay_deadline = Clock::now() + 30s;
  auto planned = Clock::now();
  while (!(replay_rc = replay->wait_for(0ms)) && Clock::now() < replay_deadline) {
    planned += std::chrono::milliseconds(3 + probe_rng() % 10);
    io.restart();
    io.poll();
    std::this_thread::sleep_until(planned);
    const auto bytes = random_bytes(probe_rng, 1 + probe_rng() % 64);
    planned_probe.insert(
        planned_probe.end(), bytes.size(),
        std::chrono::duration_cast<std::chrono::nanoseconds>(planned.time_since_epoch()).count());
    (*probe)->write(bytes);
    io.restart();
    io.poll();
    sent_probe.insert(sent_probe.end(), bytes.begin(), bytes.end());
  }
  probe_priority.end();
  ASSERT_EQ(replay_rc, std::optional<int>(0)) << test::read_file(replay_out);
  ASSERT_TRUE(wait_status(
      io, *b_api, [&](const nlohmann::json& st) { return probe_in(st) == sent_probe.size(); },
      10s));
  ASSERT_TRUE(b->signal(SIGTERM));
  EXPECT_EQ(b->wait_for(5s), std::optional<int>(0));
  const std::string replay_text = test::read_file(replay_out);
  EXPECT_NE(replay_text.find("replayed " + std::to_string(sent_sonar.size() + sent_gps.size()) +
                             " bytes"),
            std::string::npos)
      << replay_text;

  const auto files_b = test::log_files(b_dir / "state/logs");
  ASSERT_EQ(files_b.size(), 1u);
  const test::LogContents log_b = test::read_log(files_b[0]);
  ASSERT_EQ(log_b.concatenated("/rov/rx"), sent_probe);
  // The probe's timing error: the noise this machine put on a sleep-then-write into a pty read
  // by daemon B while the replay played, which no replay controls.
  const TimingError noise = timing_error(planned_probe, byte_times(log_b.topics.at("/rov/rx")));
  for (const std::string topic : {"/sonar/rx", "/gps/rx"}) {
    ASSERT_EQ(log_b.concatenated(topic), log_a.concatenated(topic)) << topic;
    const auto ta = byte_times(log_a.topics.at(topic));
    const auto tb = byte_times(log_b.topics.at(topic));
    ASSERT_EQ(ta.size(), tb.size());
    // The replay started at some moment: what must match is the pace, so each byte's delay is
    // measured against the typical delay (the median) of the whole stream.
    const TimingError replayed = timing_error(ta, tb);
    std::printf(
        "%s: %zu bytes; replay timing error per byte: median %.3f ms, p90 %.3f ms, max "
        "%.3f ms, %.1f %% within 1 ms; the probe's at the same time: median %.3f ms, p90 %.3f "
        "ms, p99 %.3f ms, max %.3f ms%s\n",
        topic.c_str(), ta.size(), replayed.p50_ms, replayed.p90_ms, replayed.max_ms,
        100.0 * replayed.within_1ms, noise.p50_ms, noise.p90_ms, noise.p99_ms, noise.max_ms,
        realtime ? "" : " (no real-time priority)");
    // Within 0.5 ms (median) and 1 ms (nine bytes in ten) on a quiet machine. On a busy one,
    // within what the probe showed at the same moments: twice its median; for nine bytes in
    // ten, twice its 90th percentile or its 99th, whichever is more (the GPS stream is 30
    // sentences: three caught by one of the machine's stalls are a tenth of it).
    EXPECT_LE(replayed.p50_ms, std::max(0.5, 2.0 * noise.p50_ms)) << topic;
    EXPECT_LE(replayed.p90_ms, std::max({1.0, 2.0 * noise.p90_ms, noise.p99_ms})) << topic;
  }
  test::expect_mcap_core_agrees(files_a[0]);
  test::expect_mcap_core_agrees(files_b[0]);
}

TEST(AcquisitionLogE2E, KillNineDuringHeavyWritingLosesAtMostTheFlushInterval) {
  test::TempDir dir;
  boost::asio::io_context io;
  auto sonar = sim::PtyEndpoint::create(io, {dir / "sonar", 0, 16 << 20});
  ASSERT_TRUE(sonar);
  test::DaemonProcess d;
  ASSERT_TRUE(
      d.start({{"acquisition_log", {{"flush_interval_ms", 200}, {"fsync_interval_ms", 1000}}},
               {"devices", {{"sonar", raw_device(dir / "sonar")}}}}))
      << d.error();
  auto api = d.connect();
  ASSERT_TRUE(api) << d.output();
  ASSERT_TRUE(wait_status(io, *api, all_devices_open, 10s));

  // About 1 MB/s for 2.5 s plus a random part of a second, so the kill lands anywhere in the
  // flush cycle. Sampled as it goes: (time, bytes handed to the pty so far), and the times
  // the log file grew (each growth is a flush: the writer's cadence as this machine gives it).
  std::mt19937 rng(std::random_device{}());
  protocol::ByteVector sent;
  std::vector<std::pair<Clock::time_point, std::size_t>> progress;
  std::vector<Clock::time_point> growths;
  std::uintmax_t file_size = 0;
  fs::path file;
  const auto end = Clock::now() + 2500ms + std::chrono::milliseconds(rng() % 1000);
  while (Clock::now() < end) {
    const auto b = random_bytes(rng, 2048);
    (*sonar)->write(b);
    sent.insert(sent.end(), b.begin(), b.end());
    test::run_for(io, 2ms);
    const auto now = Clock::now();
    progress.emplace_back(now, (*sonar)->bytes_written());
    if (file.empty()) {
      const auto files = test::log_files(d.state_dir() / "logs");
      if (!files.empty()) file = files.front();
    }
    std::error_code ec;
    if (const auto size = file.empty() ? 0 : fs::file_size(file, ec); !ec && size > file_size) {
      file_size = size;
      growths.push_back(now);
    }
  }
  ASSERT_TRUE(d.process().signal(SIGKILL));
  const auto killed = Clock::now();
  ASSERT_TRUE(d.process().wait_for(5s));

  const auto files = test::log_files(d.state_dir() / "logs");
  ASSERT_EQ(files.size(), 1u);
  const test::LogContents log = test::read_log(files[0]);
  EXPECT_FALSE(log.scan.complete);
  const protocol::ByteVector logged = log.concatenated("/sonar/rx");
  ASSERT_LE(logged.size(), sent.size());
  ASSERT_TRUE(std::equal(logged.begin(), logged.end(), sent.begin())) << "not a prefix";
  // When was the first byte that is missing handed to the pty?
  Clock::time_point first_lost = killed;
  for (const auto& [t, n] : progress) {
    if (n > logged.size()) {
      first_lost = t;
      break;
    }
  }
  const auto ms = [](Clock::duration span) {
    return std::chrono::duration<double, std::milli>(span).count();
  };
  const double lost_ms = ms(killed - first_lost);
  // Baselines from this run. The flush cadence: the longest wait between two growths of the
  // file, the last one (to the kill) included. The path to the log: how long after it was
  // handed to the pty each logged chunk was read by the daemon, at most.
  double cadence_ms = 0.0;
  for (std::size_t i = 0; i < growths.size(); ++i) {
    cadence_ms =
        std::max(cadence_ms, ms((i + 1 < growths.size() ? growths[i + 1] : killed) - growths[i]));
  }
  double path_ms = 0.0;
  std::size_t offset = 0;
  for (const auto& piece : log.topics.at("/sonar/rx")) {
    const auto handed = std::find_if(progress.begin(), progress.end(),
                                     [&](const auto& p) { return p.second > offset; });
    if (handed != progress.end()) {
      const auto read =
          Clock::time_point(std::chrono::nanoseconds(static_cast<std::int64_t>(piece.mono_ns)));
      path_ms = std::max(path_ms, ms(read - handed->first));
    }
    offset += piece.bytes.size();
  }
  std::printf(
      "kill -9 after %zu bytes sent: %zu logged; the last %.0f ms were lost; the file "
      "grew %zu times, at most %.0f ms apart (flush interval 200 ms); reads at most "
      "%.0f ms after the bytes were handed over\n",
      sent.size(), logged.size(), lost_ms, growths.size(), cadence_ms, path_ms);
  // The writer flushed as it went, not only when it stopped: a 2.5 s stream with a 200 ms
  // flush interval grows the file a dozen times; fewer than three is no flushing at all.
  EXPECT_GE(growths.size(), 3u);
  // What was lost is at most one flush cadence, plus the time the last bytes spent on their
  // way to the daemon (each measured in this run, so a loaded machine stretches both sides),
  // plus the sampling step of this loop.
  EXPECT_LE(lost_ms, cadence_ms + path_ms + 20.0);

  // Readable as it is by @mcap/core too; then recovered both ways.
  test::expect_mcap_core_agrees(files[0]);
  const fs::path copy = dir / "recovered.mcap";
  const std::string out = test::run_cavemap(
      {"log", "recover", files[0].string(), "-o", copy.string()}, dir / "recover.out");
  EXPECT_NE(out.find("recovered"), std::string::npos) << out;
  test::run_cavemap({"log", "recover", files[0].string()}, dir / "recover2.out");
  for (const fs::path& f : {copy, files[0]}) {
    const test::LogContents r = test::read_log(f);
    EXPECT_TRUE(r.scan.complete) << f;
    EXPECT_TRUE(r.scan.issues.empty()) << f;
    EXPECT_EQ(r.concatenated("/sonar/rx"), logged) << f;
    test::expect_mcap_core_agrees(f);
  }
  EXPECT_EQ(test::read_file(copy), test::read_file(files[0]));
  const std::string info = test::run_cavemap({"log", "info", files[0].string()}, dir / "info.out");
  EXPECT_NE(info.find("complete, indexed, summary CRC ok"), std::string::npos) << info;
  const std::string again =
      test::run_cavemap({"log", "recover", files[0].string()}, dir / "again.out");
  EXPECT_NE(again.find("complete already"), std::string::npos) << again;
}

// A complete log the daemon wrote, with a block of zeros written into its middle (a bad sector,
// a torn copy): `log info` says where the damage is and what it cost, and `log recover` keeps
// every message outside the chunks the zeros touched, keeps the original beside it, and
// writes a file both readers, ours and @mcap/core, read in full.
TEST(AcquisitionLogE2E, RecoverSkipsADamagedRegionAndKeepsEverythingAfterIt) {
  test::TempDir dir;
  boost::asio::io_context io;
  auto sonar = sim::PtyEndpoint::create(io, {dir / "sonar", 0, 16 << 20});
  auto gps = sim::PtyEndpoint::create(io, {dir / "gps", 0, 1 << 20});
  ASSERT_TRUE(sonar && gps);
  test::DaemonProcess d;
  ASSERT_TRUE(d.start(
      {{"acquisition_log", {{"flush_interval_ms", 100}}},
       {"devices", {{"sonar", raw_device(dir / "sonar")}, {"gps", raw_device(dir / "gps")}}}}))
      << d.error();
  auto api = d.connect();
  ASSERT_TRUE(api) << d.output();
  ASSERT_TRUE(wait_status(io, *api, all_devices_open, 10s));
  // About 1 MB/s of sonar bytes and a sentence a tenth of a second, for three seconds.
  std::mt19937 rng(11);
  const auto end = Clock::now() + 3s;
  for (int i = 0; Clock::now() < end; ++i) {
    (*sonar)->write(random_bytes(rng, 2048));
    if (i % 50 == 0) (*gps)->write(protocol::as_bytes("$GPGGA,031919.00,,,,,0,00,,,M,,,,*4B\r\n"));
    test::run_for(io, 2ms);
  }
  ASSERT_TRUE(test::run_until(
      io, [&] { return (*sonar)->backlog() == 0 && (*gps)->backlog() == 0; }, 5s));
  test::run_for(io, 300ms);
  EXPECT_EQ(d.stop(), std::optional<int>(0));
  const auto files = test::log_files(d.state_dir() / "logs");
  ASSERT_EQ(files.size(), 1u);
  const fs::path log = files[0];

  // Where every message of the intact file sits: its chunk, by the summary's index.
  struct Where final : protocol::mcap::McapVisitor {
    void on_message(const protocol::mcap::MessageView& m, const protocol::mcap::Channel& c,
                    const protocol::mcap::MessagePosition& p) override {
      messages.push_back({c.topic, m.sequence, p.chunk_offset});
    }
    struct M {
      std::string topic;
      std::uint32_t sequence;
      std::uint64_t chunk;
    };
    std::vector<M> messages;
  } where;
  std::string bytes = test::read_file(log);
  ASSERT_TRUE(protocol::mcap::scan(protocol::as_bytes(bytes), where));
  const auto summary = protocol::mcap::read_summary(protocol::as_bytes(bytes));
  ASSERT_TRUE(summary);
  ASSERT_GE(summary->chunk_indexes.size(), 10u);
  // 26,788 zero bytes two thirds of the way in, as the report found them.
  const std::uint64_t zero_at = bytes.size() * 2 / 3, zero_len = 26788;
  // A chunk is lost when the zeros change any of its bytes but its two time fields (which its
  // CRC does not cover and a reader does not need).
  const auto changes = [&](std::uint64_t from, std::uint64_t to) {
    for (std::uint64_t i = std::max(from, zero_at); i < std::min(to, zero_at + zero_len); ++i) {
      const bool times = i >= from + 9 && i < from + 25;
      if (!times && bytes[static_cast<std::size_t>(i)] != '\0') return true;
    }
    return false;
  };
  std::map<std::string, std::set<std::uint32_t>> lost;
  std::size_t lost_count = 0;
  for (const auto& m : where.messages) {
    for (const auto& ci : summary->chunk_indexes) {
      if (ci.chunk_start_offset == m.chunk && changes(m.chunk, m.chunk + ci.chunk_length)) {
        lost[m.topic].insert(m.sequence);
        ++lost_count;
      }
    }
  }
  ASSERT_GT(lost_count, 0u);
  const test::LogContents intact = test::read_log(log);
  std::fill_n(bytes.begin() + static_cast<std::ptrdiff_t>(zero_at), zero_len, '\0');
  std::ofstream(log, std::ios::binary | std::ios::trunc) << bytes;

  const auto info = nlohmann::json::parse(
      test::run_cavemap({"log", "info", log.string(), "--json"}, dir / "info.json"));
  EXPECT_EQ(info["complete"], true) << info.dump();
  EXPECT_GE(info["damaged_regions"].get<int>(), 1) << info.dump();
  EXPECT_EQ(info["summary_messages"].get<std::size_t>(), where.messages.size());
  EXPECT_EQ(info["messages"].get<std::size_t>(), where.messages.size() - lost_count);
  const std::string text = test::run_cavemap({"log", "info", log.string()}, dir / "info.txt");
  EXPECT_NE(text.find("DAMAGED:"), std::string::npos) << text;
  EXPECT_EQ(text.find("UNFINISHED"), std::string::npos) << text;

  const std::string out = test::run_cavemap({"log", "recover", log.string()}, dir / "rec.out");
  EXPECT_NE(out.find("skipped"), std::string::npos) << out;
  EXPECT_NE(out.find("the original is kept as " + log.string() + ".orig"), std::string::npos)
      << out;
  EXPECT_EQ(test::read_file(log.string() + ".orig"), bytes);  // the damaged original, untouched
  const test::LogContents r = test::read_log(log);
  EXPECT_TRUE(r.scan.complete);
  EXPECT_EQ(r.scan.damaged_count, 0u);
  EXPECT_TRUE(r.scan.issues.empty()) << r.scan.issues.front().message;
  std::size_t kept = 0;
  for (const auto& [topic, pieces] : intact.topics) {
    std::vector<test::LoggedPiece> want;
    for (const auto& p : pieces) {
      if (!lost[topic].count(p.sequence)) want.push_back(p);
    }
    const auto got = r.topics.count(topic) ? r.topics.at(topic) : std::vector<test::LoggedPiece>{};
    ASSERT_EQ(got.size(), want.size()) << topic;
    for (std::size_t i = 0; i < got.size(); ++i) {
      EXPECT_EQ(got[i].sequence, want[i].sequence) << topic;
      EXPECT_EQ(got[i].utc_ns, want[i].utc_ns) << topic;
      EXPECT_EQ(got[i].bytes, want[i].bytes) << topic << " " << i;
    }
    kept += got.size();
  }
  EXPECT_EQ(kept, where.messages.size() - lost_count);
  std::printf("%zu messages in the log; %zu in the chunks the zeros touched; %zu recovered\n",
              where.messages.size(), lost_count, kept);
  test::expect_mcap_core_agrees(log);
  // `log info` on the recovered file: the gap shows as missing sequence numbers.
  const auto again = nlohmann::json::parse(
      test::run_cavemap({"log", "info", log.string(), "--json"}, dir / "again.json"));
  std::uint64_t missing = 0;
  for (const auto& c : again["channels"]) missing += c["missing_sequence"].get<std::uint64_t>();
  EXPECT_GE(missing, lost_count - lost.size());
}

namespace {

// How this machine lets the test mount a small tmpfs of its own without touching the
// machine's mounts: a private user and mount namespace (any user, where the kernel allows
// unprivileged user namespaces), or, for root, a private mount namespace alone. Each is tried
// for real (a tmpfs mounted in a scratch folder); the error says exactly what is missing.
tl::expected<std::vector<std::string>, std::string> private_mount_command(const fs::path& scratch) {
  const fs::path unshare = "/usr/bin/unshare";
  if (!fs::exists(unshare)) {
    return tl::unexpected(std::string(
        "/usr/bin/unshare is missing (Debian package util-linux, part of every Debian system)"));
  }
  std::vector<std::vector<std::string>> ways = {
      {unshare.string(), "--user", "--map-root-user", "--mount"}};
  if (::geteuid() == 0) ways.push_back({unshare.string(), "--mount"});
  fs::create_directories(scratch / "mnt");
  std::string tried;
  for (const auto& way : ways) {
    std::vector<std::string> probe = way;
    probe.insert(probe.end(), {"/bin/mount", "-t", "tmpfs", "-o", "size=1m", "tmpfs",
                               (scratch / "mnt").string()});
    auto child = sim::ChildProcess::spawn(probe, {}, scratch / "probe.out");
    if (!child) return tl::unexpected(child.error());
    const auto rc = child->wait_for(10s);
    if (rc == std::optional<int>(0)) return way;
    tried += fmt::format("\n  `{} ...` exited with {}: {}", fmt::join(way, " "),
                         rc ? std::to_string(*rc) : "no exit in 10 s",
                         test::read_file(scratch / "probe.out"));
  }
  return tl::unexpected(fmt::format(
      "this machine lets no test mount a private tmpfs:{}\n(unprivileged user namespaces are "
      "off: sysctl kernel.unprivileged_userns_clone=1 or user.max_user_namespaces > 0 allows "
      "them; or run the tests as root)",
      tried));
}

}  // namespace

// The disk-full test needs a small filesystem of its own: it runs itself again inside a
// private mount namespace (private_mount_command), where it mounts a tmpfs without touching
// the machine's mounts.
TEST(AcquisitionLogE2E, DiskFullWhileStreamingCostsTheLogNotTheDaemon) {
  if (std::getenv("CAVEMAP_IN_PRIVATE_MOUNTS") == nullptr) {
    test::TempDir dir;
    const fs::path self = fs::read_symlink("/proc/self/exe");
    const auto how = private_mount_command(dir.path());
    CAVEMAP_REQUIRE_SETUP(how.has_value(), (how ? std::string() : how.error()));
    std::vector<std::string> argv = *how;
    argv.insert(argv.end(), {self.string(),
                             "--gtest_filter=AcquisitionLogE2E."
                             "DiskFullWhileStreamingCostsTheLogNotTheDaemon"});
    auto child = sim::ChildProcess::spawn(argv, {"CAVEMAP_IN_PRIVATE_MOUNTS=1"}, dir / "child.out");
    ASSERT_TRUE(child) << child.error();
    const auto rc = child->wait_for(120s);
    const std::string out = test::read_file(dir / "child.out");
    std::printf("%s", out.c_str());
    ASSERT_EQ(rc, std::optional<int>(0)) << out;
    return;
  }

  // The whole state directory on a small disk of its own: the log, and what the API would
  // write (snapshots, fills), compete for its space.
  test::TempDir dir;
  test::DaemonProcess d;
  const fs::path disk = d.state_dir();
  fs::create_directories(disk);
  ASSERT_EQ(::mount("tmpfs", disk.c_str(), "tmpfs", 0, "size=4m"), 0) << std::strerror(errno);
  {
    // Leave about 700 kB free: below the 1 MiB warning at once, full within seconds.
    std::ofstream filler(disk / "filler", std::ios::binary);
    const std::string block(4096, 'x');
    for (int i = 0; i < (4 << 20) / 4096 - 175; ++i) filler << block;
  }
  boost::asio::io_context io;
  auto sonar = sim::PtyEndpoint::create(io, {dir / "sonar", 0, 16 << 20});
  ASSERT_TRUE(sonar);
  ASSERT_TRUE(d.start({{"acquisition_log",
                        {{"flush_interval_ms", 100},
                         {"fsync_interval_ms", 500},
                         {"low_space_warn_mb", 1},
                         {"min_free_mb", 0}}},
                       {"devices", {{"sonar", raw_device(dir / "sonar")}}}}))
      << d.error();
  auto api = d.connect();
  ASSERT_TRUE(api) << d.output();
  ASSERT_TRUE(wait_status(io, *api, all_devices_open, 10s));

  std::mt19937 rng(7);
  protocol::ByteVector sent;
  bool streaming = true;
  // 2 kB every 10 ms, for as long as the test runs.
  std::function<void()> pump;
  boost::asio::steady_timer tick(io);
  pump = [&] {
    if (!streaming) return;
    const auto b = random_bytes(rng, 2048);
    (*sonar)->write(b);
    sent.insert(sent.end(), b.begin(), b.end());
    tick.expires_after(10ms);
    tick.async_wait([&](boost::system::error_code ec) {
      if (!ec) pump();
    });
  };
  pump();

  auto warned = wait_status(
      io, *api, [](const nlohmann::json& s) { return s["log"]["warning"].is_string(); }, 10s);
  ASSERT_TRUE(warned) << d.output();
  EXPECT_NE((*warned)["log"]["warning"].get<std::string>().find("low disk space"),
            std::string::npos);
  auto full = wait_status(
      io, *api, [](const nlohmann::json& s) { return s["log"]["state"] == "fault"; }, 30s);
  ASSERT_TRUE(full) << d.output();
  const std::string fault = (*full)["log"]["fault"].get<std::string>();
  EXPECT_NE(fault.find("LOGGING STOPPED"), std::string::npos) << fault;
  EXPECT_NE(fault.find("No space left on device"), std::string::npos) << fault;
  const std::size_t journal_at_fault = d.output().size();

  // Acquisition goes on: the device keeps being read, the API keeps answering. For three
  // seconds of the outage it stays one fault, in one file, its figures current.
  const auto in_at_fault = (*full)["devices"][0]["bytes_in"].get<std::uint64_t>();
  const auto outage_end = Clock::now() + 3s;
  std::optional<nlohmann::json> still;
  while (Clock::now() < outage_end) {
    still = api->request({{"cmd", "status"}}, "STATUS");
    ASSERT_TRUE(still);
    const auto& log = (*still)["log"];
    ASSERT_EQ(log["state"], "fault") << still->dump();
    ASSERT_EQ(log["faults"], 1) << still->dump();
    ASSERT_EQ(log["files"], 1) << still->dump();
    ASSERT_LT(log["free_bytes"].get<std::uint64_t>(), 1u << 20) << still->dump();
    test::run_for(io, 100ms);
  }
  EXPECT_GT((*still)["devices"][0]["bytes_in"].get<std::uint64_t>(), in_at_fault + 20000);
  EXPECT_GT((*still)["log"]["dropped_while_stopped"].get<std::uint64_t>(), 0u);
  // The warning's free-space figure is today's, not the first one's.
  EXPECT_NE((*still)["log"]["warning"], (*warned)["log"]["warning"]) << still->dump();
  // Nothing the API writes goes into the state directory meanwhile.
  for (const char* cmd : {"snapshot", "fill"}) {
    const auto refused = api->request({{"cmd", cmd}}, "ERROR");
    ASSERT_TRUE(refused) << cmd;
    EXPECT_NE((*refused)["message"].get<std::string>().find("stopped for want of space"),
              std::string::npos)
        << refused->dump();
  }
  EXPECT_FALSE(fs::exists(disk / "snapshots"));
  // One line in the journal for the outage, not one a second.
  const std::string during = d.output().substr(journal_at_fault);
  EXPECT_EQ(during.find("acquisition log:"), std::string::npos) << during;

  // Space returns: logging resumes into a new file.
  fs::remove(disk / "filler");
  auto resumed = wait_status(
      io, *api, [](const nlohmann::json& s) { return s["log"]["state"] == "recording"; }, 10s);
  ASSERT_TRUE(resumed) << d.output();
  EXPECT_TRUE((*resumed)["log"]["fault"].is_null());
  // Some streaming into the new file (20 kB more read), then stop streaming and wait until
  // the daemon has read everything sent: the second file's tail is the stream's tail.
  const auto in_at_resume = (*resumed)["devices"][0]["bytes_in"].get<std::uint64_t>();
  ASSERT_TRUE(wait_status(
      io, *api,
      [&](const nlohmann::json& s) {
        return s["devices"][0]["bytes_in"].get<std::uint64_t>() > in_at_resume + 20000;
      },
      10s));
  streaming = false;
  tick.cancel();
  ASSERT_TRUE(wait_status(
      io, *api,
      [&](const nlohmann::json& s) {
        return s["devices"][0]["bytes_in"].get<std::uint64_t>() == sent.size();
      },
      10s));
  const auto last = api->request({{"cmd", "status"}}, "STATUS");
  ASSERT_TRUE(last);
  EXPECT_EQ((*last)["log"]["faults"], 1) << last->dump();
  const auto lost_total = (*last)["log"]["dropped_while_stopped"].get<std::uint64_t>();
  EXPECT_EQ((*last)["log"]["dropped_queue_full"], 0);
  EXPECT_EQ(d.stop(), std::optional<int>(0));
  const std::string out = d.output();
  EXPECT_NE(out.find("LOGGING STOPPED"), std::string::npos);
  EXPECT_NE(out.find("resumed"), std::string::npos);

  const auto files = test::log_files(disk / "logs");
  ASSERT_EQ(files.size(), 2u);
  const test::LogContents first = test::read_log(files[0]);
  const test::LogContents second = test::read_log(files[1]);
  EXPECT_FALSE(first.scan.complete);  // cut off by the full disk, at a record boundary
  EXPECT_EQ(first.scan.good_end, first.scan.file_size);
  EXPECT_TRUE(second.scan.complete);
  const protocol::ByteVector a = first.concatenated("/sonar/rx");
  const protocol::ByteVector b = second.concatenated("/sonar/rx");
  ASSERT_FALSE(a.empty());
  ASSERT_FALSE(b.empty());
  EXPECT_TRUE(std::equal(a.begin(), a.end(), sent.begin())) << "the first file is a prefix";
  EXPECT_TRUE(std::equal(b.rbegin(), b.rend(), sent.rbegin())) << "the second file is the tail";
  std::uint64_t resumed_lost = 0;
  int resumed_events = 0;
  for (const auto& e : second.json("/cavemap/events")) {
    if (e["type"] == "log_resumed") {
      ++resumed_events;
      resumed_lost = e["dropped_messages"].get<std::uint64_t>();
    }
  }
  EXPECT_EQ(resumed_events, 1);
  // Every message lost is counted once, the same everywhere: in the resumed event, in STATUS,
  // and as the gap in each topic's sequence numbers between the two files.
  EXPECT_GT(resumed_lost, 0u);
  EXPECT_EQ(resumed_lost, lost_total);
  std::uint64_t gaps = 0;
  for (const auto& [topic, pieces] : second.topics) {
    if (!first.topics.count(topic)) continue;
    const std::uint32_t last_seq = first.topics.at(topic).back().sequence;
    gaps += pieces.front().sequence - last_seq - 1;
  }
  EXPECT_EQ(gaps, resumed_lost);
  const std::uint64_t sonar_gap = second.topics.at("/sonar/rx").front().sequence -
                                  first.topics.at("/sonar/rx").back().sequence - 1;
  EXPECT_GT(sonar_gap, 0u);
  std::printf(
      "outage: %llu messages lost (%llu of them sonar reads); %zu + %zu sonar bytes logged "
      "of %zu\n",
      static_cast<unsigned long long>(resumed_lost), static_cast<unsigned long long>(sonar_gap),
      a.size(), b.size(), sent.size());

  test::expect_mcap_core_agrees(files[0]);
  test::expect_mcap_core_agrees(files[1]);
  test::run_cavemap({"log", "recover", files[0].string()}, dir / "recover.out");
  const test::LogContents fixed = test::read_log(files[0]);
  EXPECT_TRUE(fixed.scan.complete);
  EXPECT_EQ(fixed.concatenated("/sonar/rx"), a);
  test::expect_mcap_core_agrees(files[0]);
  ::umount(disk.c_str());
}

// cavemap log info and cavemap decode on a log written here with known contents.
TEST(AcquisitionLogE2E, LogInfoAndDecodeReadALogsChannels) {
  namespace acqlog = protocol::acqlog;
  test::TempDir dir;
  protocol::mcap::McapWriter w(protocol::mcap::WriterOptions{"", "test", 1 << 20});
  const auto sonar = w.add_channel(
      0, "/sonar/rx", "application/octet-stream",
      acqlog::raw_channel_metadata({"sonar", acqlog::RawDirection::rx, "raw", "pty"}));
  const auto gps =
      w.add_channel(0, "/gps/rx", "application/octet-stream",
                    acqlog::raw_channel_metadata({"gps", acqlog::RawDirection::rx, "", "pty"}));
  const std::uint64_t t0 = 1'800'000'000'000'000'000ULL;
  for (std::uint32_t i = 0; i < 10; ++i) {
    // A 5 s silence on the sonar after the 5th read, and sequence 7 missing on the GPS.
    const std::uint64_t t = t0 + i * 100'000'000ULL + (i >= 5 ? 5'000'000'000ULL : 0);
    w.write_message(sonar, i, t, t, protocol::as_bytes("abc"));
    if (i != 7) w.write_message(gps, i, t, t, protocol::as_bytes("$GP"));
  }
  w.finish();
  const fs::path log = dir / "log.mcap";
  {
    const auto bytes = w.take_output();
    std::ofstream(log, std::ios::binary)
        .write(reinterpret_cast<const char*>(bytes.data()),
               static_cast<std::streamsize>(bytes.size()));
  }
  const auto info = nlohmann::json::parse(
      test::run_cavemap({"log", "info", log.string(), "--json"}, dir / "info.out"));
  EXPECT_EQ(info["messages"], 19);
  EXPECT_EQ(info["complete"], true);
  EXPECT_EQ(info["indexed"], true);
  EXPECT_EQ(info["statistics_agree"], true);
  EXPECT_NEAR(info["duration_s"].get<double>(), 5.9, 1e-9);
  ASSERT_EQ(info["channels"].size(), 2u);
  EXPECT_EQ(info["channels"][0]["topic"], "/sonar/rx");
  EXPECT_EQ(info["channels"][0]["gaps"], 1);
  EXPECT_NEAR(info["channels"][0]["gap_list"][0]["seconds"].get<double>(), 5.1, 1e-9);
  EXPECT_EQ(info["channels"][1]["missing_sequence"], 1);
  const std::string text = test::run_cavemap({"log", "info", log.string()}, dir / "info.txt");
  EXPECT_NE(text.find("gaps longer than 2.0 s"), std::string::npos) << text;

  // decode picks the device's channel and the driver the log names.
  std::string out = test::run_cavemap({"decode", log.string()}, dir / "d1.out", 1);
  EXPECT_NE(out.find("--device is needed (devices in this log: sonar, gps)"), std::string::npos)
      << out;
  out = test::run_cavemap({"decode", log.string(), "--device", "rov"}, dir / "d2.out", 1);
  EXPECT_NE(out.find("no device \"rov\""), std::string::npos) << out;
  out = test::run_cavemap({"decode", log.string(), "--device", "gps"}, dir / "d3.out", 1);
  EXPECT_NE(out.find("does not say which driver gps used; give --format"), std::string::npos)
      << out;
  out = test::run_cavemap({"decode", log.string(), "--device", "sonar"}, dir / "d4.out", 1);
  EXPECT_NE(out.find("driver \"raw\" decodes nothing"), std::string::npos) << out;
  out = test::run_cavemap(
      {"decode", "--device", "sonar", (dir / "info.out").string(), "--driver", "x"}, dir / "d5.out",
      1);
  EXPECT_NE(out.find("--device applies only to acquisition logs"), std::string::npos) << out;
}

// cavemap decode straight out of a log: the driver the log names, the bytes of that device.
TEST(AcquisitionLogE2E, DecodeReadsADevicesBytesOutOfALog) {
  namespace acqlog = protocol::acqlog;
  test::TempDir dir;
  protocol::mcap::McapWriter w(protocol::mcap::WriterOptions{"", "test", 1 << 20});
  const auto gps =
      w.add_channel(0, "/gps/rx", "application/octet-stream",
                    acqlog::raw_channel_metadata({"gps", acqlog::RawDirection::rx, "nmea", "pty"}));
  const auto tx =
      w.add_channel(0, "/gps/tx", "application/octet-stream",
                    acqlog::raw_channel_metadata({"gps", acqlog::RawDirection::tx, "nmea", "pty"}));
  // A GGA like the BU-353-S4's (docs/protocols/nmea-kcf.md, "Sentences"), split across reads at an
  // awkward place.
  const std::string gga = "$GPGGA,030719.000,3747.0873,S,17518.8938,E,1,08,1.1,59.9,M,,,,*";
  const std::string sentence = gga + "28\r\n";
  const std::uint64_t t0 = 1'800'000'000'000'000'000ULL;
  w.write_message(gps, 0, t0, 5, protocol::as_bytes(sentence.substr(0, 20)));
  w.write_message(tx, 0, t0, 5, protocol::as_bytes("must not be decoded\r\n"));
  w.write_message(gps, 1, t0 + 1, 6, protocol::as_bytes(sentence.substr(20)));
  w.finish();
  const fs::path log = dir / "log.mcap";
  {
    const auto bytes = w.take_output();
    std::ofstream(log, std::ios::binary)
        .write(reinterpret_cast<const char*>(bytes.data()),
               static_cast<std::streamsize>(bytes.size()));
  }
  const fs::path raw = dir / "capture.raw";
  std::ofstream(raw, std::ios::binary) << sentence;
  const std::string from_log = test::run_cavemap({"decode", log.string()}, dir / "log.out");
  const std::string from_raw =
      test::run_cavemap({"decode", "--driver", "nmea", raw.string()}, dir / "raw.out");
  EXPECT_NE(from_log.find("\"type\":\"fix\""), std::string::npos) << from_log;
  EXPECT_EQ(from_log, from_raw);  // the same lines as decoding the capture itself
}
