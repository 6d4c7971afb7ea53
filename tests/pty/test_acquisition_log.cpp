// The acquisition log component in process, with a device session on a pty and the test line
// driver: both directions of raw bytes, decoded records and device events on their channels,
// the flush interval, rotation by size and on SIGHUP (never overwriting), an unwritable
// directory, a full queue, and a pause for low space.

#include <gtest/gtest.h>

#include <fstream>
#include <random>

#include "cavemap/daemon/acquisition_log.hpp"
#include "cavemap/daemon/api_server.hpp"
#include "cavemap/daemon/config.hpp"
#include "cavemap/daemon/watch_hub.hpp"
#include "cavemap/drivers/clock.hpp"
#include "cavemap/drivers/device_session.hpp"
#include "cavemap/protocol/acqlog/channel_layout.hpp"
#include "cavemap/protocol/common/log.hpp"
#include "cavemap/sim/pty_endpoint.hpp"
#include "line_driver.hpp"
#include "mcap_check.hpp"
#include "test_support.hpp"

using namespace cavemap;
using namespace std::chrono_literals;
namespace fs = std::filesystem;

namespace {

struct LogRig : testing::Test {
  boost::asio::io_context io;
  test::TempDir dir;
  drivers::Bus bus;
  drivers::FanoutRawSink raw_sink;
  daemon::DaemonConfig config;
  daemon::ApiServer api{io, daemon::ApiConfig{}, nlohmann::json::object()};
  daemon::WatchHub watch{api};
  daemon::AppContext context{io, config, bus, raw_sink, api, watch, [](std::string_view) {}};
  daemon::AcquisitionLogConfig log_config;
  daemon::LogFileOptions file_options;
  std::unique_ptr<daemon::AcquisitionLog> log;
  std::unique_ptr<sim::PtyEndpoint> device;
  std::unique_ptr<drivers::DeviceSession> session;

  void SetUp() override {
    log_config.flush_interval = 50ms;
    log_config.fsync_interval = 200ms;
    file_options.directory = dir / "logs";
    file_options.library = "cavemapd test";
    file_options.config = {{"devices", {{"sonar", {{"driver", "line"}}}}}};
    file_options.devices = {{"sonar", "line", "serial:test-pty"}};
    file_options.retry_interval = 200ms;
  }

  void start_log() {
    log = std::make_unique<daemon::AcquisitionLog>(context, log_config, file_options);
    log->start();
  }

  void start_device() {
    auto d = sim::PtyEndpoint::create(io, {dir / "sonar", 0, 1 << 20});
    ASSERT_TRUE(d);
    device = std::move(*d);
    drivers::DeviceConfig c;
    c.serial.path = (dir / "sonar").string();
    session = std::make_unique<drivers::DeviceSession>(
        io, "sonar", c.describe_link(), c.transport_factory(), std::make_unique<test::LineDriver>(),
        raw_sink, bus, drivers::ReopenBackoff{50ms, 200ms});
    session->start();
    ASSERT_TRUE(test::run_until(
        io, [&] { return session->state() != protocol::DeviceState::absent; }, 5s));
  }

  bool wait_log(const std::function<bool(const nlohmann::json&)>& pred,
                std::chrono::milliseconds timeout = 5s) {
    return test::run_until(
        io, [&] { return pred(*log->status()); }, timeout);
  }
};

}  // namespace

TEST_F(LogRig, RecordsBothDirectionsDecodedRecordsAndDeviceEvents) {
  start_log();
  start_device();
  const std::string sent =
      "hello\nPI"
      "NG\nworld\n";
  // Two reads: the line "PING" is split between them.
  device->write(protocol::as_bytes(sent.substr(0, 4)));
  ASSERT_TRUE(test::run_until(
      io, [&] { return session->status().bytes_in == 4; }, 5s));
  device->write(protocol::as_bytes(sent.substr(4)));
  ASSERT_TRUE(test::run_until(
      io, [&] { return device->bytes_received() == 5; }, 5s));  // PONG\n
  const auto status = session->status();
  EXPECT_EQ(status.bytes_in, sent.size());

  // On the disk while the file is still open: the flush timer wrote it, not a stop or a
  // rotation (none has happened). How soon is the flush interval's business, which a loaded
  // machine stretches; that it happens at all, with nothing else to make it, is asserted here.
  fs::path file;
  ASSERT_TRUE(test::run_until(
      io,
      [&] {
        const auto files = test::log_files(dir / "logs");
        if (files.empty()) return false;
        file = files.back();
        return test::read_log(file).concatenated("/sonar/rx").size() == sent.size();
      },
      10s));
  EXPECT_FALSE(test::read_log(file).scan.complete);
  EXPECT_EQ(test::log_files(dir / "logs").size(), 1u);

  session->stop();
  log->stop();
  const test::LogContents c = test::read_log(file);
  EXPECT_TRUE(c.scan.complete);
  EXPECT_TRUE(c.scan.issues.empty());
  EXPECT_EQ(protocol::as_chars(c.concatenated("/sonar/rx")), sent);
  EXPECT_EQ(protocol::as_chars(c.concatenated("/sonar/tx")), "PONG\n");
  // The line driver decodes lines other than PING into aux records.
  const auto aux = c.json("/sonar/aux");
  ASSERT_EQ(aux.size(), 3u);
  EXPECT_EQ(aux[0]["type"], "aux");
  EXPECT_EQ(aux[0]["text"], "hello");
  EXPECT_EQ(aux[2]["text"], "world");
  std::vector<std::string> states, types;
  for (const auto& e : c.json("/cavemap/events")) {
    types.push_back(e["type"]);
    if (e["type"] == "device_event") states.push_back(e["state"]);
    if (e["type"] == "config") {
      EXPECT_EQ(e["config"]["devices"]["sonar"]["driver"], "line");
    }
  }
  EXPECT_EQ(types.front(), "log_start");
  EXPECT_EQ(types.back(), "log_stop");
  EXPECT_NE(std::find(types.begin(), types.end(), "config"), types.end());
  EXPECT_NE(std::find(states.begin(), states.end(), "opening"), states.end());
  EXPECT_NE(std::find(states.begin(), states.end(), "absent"), states.end());  // on stop
  // Receive times: UTC as log time, monotonic as publish time, both from the read handler.
  for (const auto& p : c.topics.at("/sonar/rx")) {
    EXPECT_GT(p.utc_ns, 1'600'000'000'000'000'000ULL);
    EXPECT_LT(p.mono_ns, p.utc_ns);
  }
  const auto& meta = c.scan.channels;
  bool raw_meta = false;
  for (const auto& [id, ch] : meta) {
    if (ch.topic == "/sonar/rx") {
      raw_meta = true;
      EXPECT_EQ(ch.metadata.at("driver"), "line");
      EXPECT_EQ(ch.metadata.at("link"), "serial:test-pty");
      EXPECT_EQ(ch.metadata.at("publish_time"), protocol::acqlog::kPublishTimeIsMonotonic);
    }
    if (ch.topic == "/sonar/aux") {
      EXPECT_NE(ch.schema_id, 0);
    }
  }
  EXPECT_TRUE(raw_meta);
  test::expect_mcap_core_agrees(file);
}

TEST_F(LogRig, RotatesBySizeAndOnReopenWithoutOverwritingAndKeepsSequences) {
  file_options.rotate_bytes = 24 * 1024;
  start_log();
  start_device();
  std::mt19937 rng(3);
  std::string sent;
  for (int i = 0; i < 80; ++i) {
    for (int k = 0; k < 10; ++k) {  // lines the line framer takes (at most 64 bytes)
      std::string line(20 + rng() % 40, static_cast<char>('a' + i % 26));
      line += '\n';
      device->write(protocol::as_bytes(line));
      sent += line;
    }
    // Each batch read before the next is written: the log sees 80 spaced bursts.
    ASSERT_TRUE(test::run_until(
        io, [&] { return session->status().bytes_in == sent.size(); }, 5s));
    if (i == 40) log->reopen_files();  // SIGHUP
  }
  session->stop();
  log->stop();
  const auto files = test::log_files(dir / "logs");
  ASSERT_GE(files.size(), 3u);
  std::string logged;
  std::uint32_t next_sequence = 0;
  for (const auto& f : files) {
    const test::LogContents c = test::read_log(f);
    EXPECT_TRUE(c.scan.complete) << f;
    logged += protocol::as_chars(c.concatenated("/sonar/rx"));
    if (c.topics.count("/sonar/rx")) {
      for (const auto& p : c.topics.at("/sonar/rx")) EXPECT_EQ(p.sequence, next_sequence++);
    }
    // Every file stands alone: its own config event.
    bool has_config = false;
    for (const auto& e : c.json("/cavemap/events")) has_config |= e["type"] == "config";
    EXPECT_TRUE(has_config) << f;
    test::expect_mcap_core_agrees(f);
  }
  EXPECT_EQ(logged, sent);
  EXPECT_EQ(log->status()->at("files"), files.size());
}

TEST_F(LogRig, AnUnwritableDirectoryIsALoudFaultUntilItIsFixed) {
  std::ofstream(dir / "blocked") << "a file where the log directory should be";
  file_options.directory = dir / "blocked" / "logs";
  start_log();
  start_device();
  ASSERT_TRUE(wait_log([](const nlohmann::json& s) { return s["state"] == "fault"; }));
  const auto s = *log->status();
  EXPECT_NE(s["fault"].get<std::string>().find("LOGGING STOPPED: cannot create"), std::string::npos)
      << s.dump();
  EXPECT_NE(log->status_line().find("LOG LOGGING STOPPED"), std::string::npos);
  // Acquisition does not care.
  device->write(protocol::as_bytes("still here\n"));
  ASSERT_TRUE(test::run_until(
      io, [&] { return session->status().records == 1; }, 5s));
  ASSERT_TRUE(wait_log([](const nlohmann::json& st) {
    return st["dropped_while_stopped"].get<std::uint64_t>() > 0;
  }));
  fs::remove(dir / "blocked");
  ASSERT_TRUE(wait_log([](const nlohmann::json& st) { return st["state"] == "recording"; }));
  session->stop();
  log->stop();
  const auto files = test::log_files(dir / "blocked" / "logs");
  ASSERT_EQ(files.size(), 1u);
  bool resumed = false;
  for (const auto& e : test::read_log(files[0]).json("/cavemap/events")) {
    resumed |= e["type"] == "log_resumed";
  }
  EXPECT_TRUE(resumed);
}

TEST_F(LogRig, AFullQueueDropsAndCountsInsteadOfBlockingTheLoop) {
  log_config.queue_bytes = 64 * 1024;
  start_log();
  const protocol::ByteVector chunk(1024, 0x55);
  constexpr int kChunks = 20000;
  // 20 MB offered at once into a 64 kB queue. A queue that waited for its writer would drop
  // nothing; this one drops, counts, and returns (what an offer costs when full is measured
  // against an accepted one by the acqlog_queue_full benchmark, docs/benchmarks.md).
  for (int i = 0; i < kChunks; ++i) {
    log->on_raw("sonar", drivers::Direction::rx, drivers::now(), chunk);
  }
  EXPECT_EQ(log->accepted() + log->dropped_queue_full(), static_cast<std::uint64_t>(kChunks));
  EXPECT_GT(log->dropped_queue_full(), 0u);
  log->stop();  // writes what was accepted, and the drop report
  const auto files = test::log_files(dir / "logs");
  ASSERT_EQ(files.size(), 1u);
  const test::LogContents c = test::read_log(files[0]);
  EXPECT_EQ(c.topics.at("/sonar/rx").size(), log->accepted());
  std::uint64_t reported = 0;
  for (const auto& e : c.json("/cavemap/events")) {
    if (e["type"] == "log_dropped") reported += e["dropped_messages"].get<std::uint64_t>();
  }
  EXPECT_EQ(reported, log->dropped_queue_full());
  EXPECT_EQ(log->status()->at("dropped_queue_full"), log->dropped_queue_full());
}

TEST_F(LogRig, PausesRatherThanFillingTheDisk) {
  file_options.min_free_bytes = std::uint64_t{1} << 60;  // more than any disk has
  file_options.low_space_warn_bytes = std::uint64_t{1} << 61;
  start_log();
  ASSERT_TRUE(wait_log([](const nlohmann::json& s) { return s["state"] == "paused"; }));
  const auto s = *log->status();
  EXPECT_NE(s["fault"].get<std::string>().find("LOGGING PAUSED"), std::string::npos) << s.dump();
  EXPECT_NE(s["warning"].get<std::string>().find("low disk space"), std::string::npos);
  log->stop();
  EXPECT_TRUE(test::log_files(dir / "logs").empty());
}

TEST_F(LogRig, TwoFilesInTheSameSecondGetDistinctNamesAndNothingIsOverwritten) {
  const auto now = daemon::LogFileWriter::Clock::now();
  daemon::LogFileWriter a(file_options, log::get("log"));
  daemon::LogFileWriter b(file_options, log::get("log"));
  a.start(now);
  b.start(now);
  b.rotate("again", now);
  ASSERT_EQ(a.snapshot().state, daemon::LogState::recording);
  const std::string first = a.snapshot().file;
  a.stop("done");
  b.stop("done");
  const auto files = test::log_files(dir / "logs");
  ASSERT_EQ(files.size(), 3u);
  EXPECT_EQ(files[0].string(), first);
  for (const auto& f : files) EXPECT_TRUE(test::read_log(f).scan.complete) << f;
  // Each later name is the first one with -2, -3 (same second) or a later second.
  EXPECT_NE(files[1], files[0]);
  EXPECT_NE(files[2], files[1]);
}
