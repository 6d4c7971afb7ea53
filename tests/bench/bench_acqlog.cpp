// The acquisition log's costs (docs/benchmarks.md):
//  - writing: the whole component (event-loop copy, queue, writer thread, JSON of the decoded
//    records, MCAP encoding, write(2) every 200 ms, fdatasync every second) fed the traffic of
//    all four devices at their full line rates, as CPU % of one core; the baseline, measured
//    alongside, appends the same raw bytes to a file with plain write(2) on the same schedule;
//  - reading: a linear scan of a log (every chunk CRC checked, every message delivered) in
//    MB/s; the baseline is zlib's CRC-32 over the same bytes, the least any checking reader does.

#include <fcntl.h>
#include <sys/resource.h>
#include <unistd.h>

#include <fmt/format.h>
#include <boost/asio/io_context.hpp>

#include <thread>

#include "bench.hpp"
#include "cavemap/daemon/acquisition_log.hpp"
#include "cavemap/daemon/api_server.hpp"
#include "cavemap/daemon/config.hpp"
#include "cavemap/daemon/watch_hub.hpp"
#include "cavemap/protocol/acqlog/mcap_reader.hpp"
#include "cavemap/protocol/acqlog/mcap_writer.hpp"
#include "test_support.hpp"

namespace cavemap::bench {

namespace {

double process_cpu_seconds() {
  rusage u{};
  ::getrusage(RUSAGE_SELF, &u);
  auto s = [](const timeval& t) {
    return static_cast<double>(t.tv_sec) + static_cast<double>(t.tv_usec) / 1e6;
  };
  return s(u.ru_utime) + s(u.ru_stime);
}

// One simulated second of all four devices at their line rates (8N1: baud / 10 bytes/s):
// sonar 115200 baud (20 reads of 576 bytes, 20 pings of 500 bins, 20 commands sent), ROV
// 9600 (10 reads of 96 bytes, 10 telemetry records), tether and GPS 4800 (8 reads of 60
// bytes each; 1 tether offset, 6 GPS records).
using RawEntry = std::tuple<std::string, drivers::Direction, protocol::ByteVector>;
using RecordEntry = std::pair<std::string, protocol::Record>;
struct Second {
  std::vector<RawEntry> raw;
  std::vector<RecordEntry> records;
};

Second make_second() {
  Second s;
  auto add_raw = [&](const char* dev, drivers::Direction d, int n, std::size_t size) {
    for (int i = 0; i < n; ++i) {
      protocol::ByteVector b(size);
      for (std::size_t k = 0; k < size; ++k)
        b[k] = static_cast<std::uint8_t>(k * 31 + static_cast<std::size_t>(i));
      s.raw.emplace_back(dev, d, std::move(b));
    }
  };
  add_raw("sonar", drivers::Direction::rx, 20, 576);
  add_raw("sonar", drivers::Direction::tx, 20, 14);
  add_raw("rov", drivers::Direction::rx, 10, 96);
  add_raw("tether", drivers::Direction::rx, 8, 60);
  add_raw("gps", drivers::Direction::rx, 8, 60);
  for (int i = 0; i < 20; ++i) {
    protocol::SonarPing p;
    p.bearing = static_cast<std::uint16_t>(i * 32);
    p.range_m = 30.0;
    p.bin_length_m = 0.06;
    p.intensities.resize(500);
    for (std::size_t k = 0; k < 500; ++k)
      p.intensities[k] = static_cast<std::uint8_t>(k ^ static_cast<std::size_t>(i));
    s.records.emplace_back("sonar", p);
  }
  for (int i = 0; i < 10; ++i) {
    protocol::RovTelemetry t;
    t.source = "pro4";
    t.heading_mag_deg = 120.5;
    t.depth_m = 12.25;
    t.pitch_deg = 1.0;
    t.roll_deg = -2.0;
    t.water_temp_c = 11.5;
    s.records.emplace_back("rov", t);
  }
  protocol::TetherOffset off;
  off.valid = true;
  off.dn_m = 10.0;
  s.records.emplace_back("tether", off);
  for (int i = 0; i < 6; ++i) {
    protocol::GnssFix f;
    f.sentence = "GGA";
    f.talker = "GP";
    f.lat_deg = -37.78;
    f.lon_deg = 175.31;
    f.quality = 1;
    f.satellites = 8;
    f.hdop = 1.1;
    s.records.emplace_back("gps", f);
  }
  return s;
}

// Feeds `seconds` of traffic: paced in 10 ms slots (as the devices would, so the writer's
// wake-ups, 200 ms flushes and 1 s syncs happen as often as in the daemon), or unpaced.
template <class Deliver>
void feed(const Second& second, int seconds, bool paced, Deliver&& deliver) {
  constexpr int kSlots = 100;
  auto next = std::chrono::steady_clock::now();
  for (int s = 0; s < seconds; ++s) {
    for (int slot = 0; slot < kSlots; ++slot) {
      for (std::size_t i = static_cast<std::size_t>(slot); i < second.raw.size(); i += kSlots) {
        deliver(&second.raw[i], static_cast<const RecordEntry*>(nullptr));
      }
      for (std::size_t i = static_cast<std::size_t>(slot); i < second.records.size(); i += kSlots) {
        deliver(static_cast<const RawEntry*>(nullptr), &second.records[i]);
      }
      if (paced) {
        next += std::chrono::milliseconds(1000 / kSlots);
        std::this_thread::sleep_until(next);
      }
    }
  }
}

struct LogRun {
  double cpu_s = 0.0;
  double wall_s = 0.0;
  std::uint64_t file_bytes = 0;
  std::uint64_t dropped = 0;
};

LogRun run_log(const Second& second, int seconds, bool paced) {
  test::TempDir dir;
  boost::asio::io_context io;
  drivers::Bus bus;
  drivers::FanoutRawSink raw_sink;
  daemon::DaemonConfig config;
  daemon::ApiServer api(io, daemon::ApiConfig{}, nlohmann::json::object());
  daemon::WatchHub watch{api};
  daemon::AppContext context{io, config, bus, raw_sink, api, watch, [](std::string_view) {}};
  daemon::AcquisitionLogConfig lc;        // the defaults: 200 ms flush, 1 s fdatasync
  lc.queue_bytes = std::size_t{1} << 30;  // nothing dropped: every item costs what it costs
  daemon::LogFileOptions fo;
  fo.directory = dir / "logs";
  fo.library = "bench";
  fo.rotate_bytes = std::uint64_t{1} << 40;
  fo.rotate_interval = std::chrono::seconds(86400);
  fo.devices = {{"sonar", "seanet", ""},
                {"rov", "videoray-pro4", ""},
                {"tether", "nmea", ""},
                {"gps", "nmea", ""}};
  daemon::AcquisitionLog log(context, lc, fo);
  log.start();
  LogRun r;
  protocol::RxTime t{1'000'000'000, 1'700'000'000'000'000'000};
  const double c0 = process_cpu_seconds();
  r.wall_s = bench::seconds([&] {
    feed(second, seconds, paced, [&](const auto* raw, const auto* record) {
      t.steady_ns += 10'000'000;
      t.utc_ns += 10'000'000;
      if (raw != nullptr) log.on_raw(std::get<0>(*raw), std::get<1>(*raw), t, std::get<2>(*raw));
      if (record != nullptr) bus.publish(record->first, record->second);
    });
    log.stop();
  });
  r.cpu_s = process_cpu_seconds() - c0;
  for (const auto& e : std::filesystem::directory_iterator(dir / "logs"))
    r.file_bytes += e.file_size();
  r.dropped = log.dropped_queue_full();
  return r;
}

}  // namespace

CAVEMAP_BENCH(acqlog_write) {
  const int seconds = ctx.pick(1, 10, 60);
  const Second second = make_second();
  std::uint64_t raw_per_second = 0;
  for (const auto& [d, dir, b] : second.raw) raw_per_second += b.size();

  // Baseline: the raw bytes alone, appended with write(2) every 200 ms, fdatasync every s.
  test::TempDir dir;
  double baseline_cpu = 0.0;
  {
    const int fd = ::open((dir / "baseline.raw").c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    protocol::ByteVector batch;
    int slots = 0;
    const double c0 = process_cpu_seconds();
    feed(second, seconds, true, [&](const auto* raw, const auto*) {
      if (raw != nullptr)
        batch.insert(batch.end(), std::get<2>(*raw).begin(), std::get<2>(*raw).end());
      if (++slots % 20 == 0) {
        if (::write(fd, batch.data(), batch.size()) < 0) ctx.note("baseline write failed");
        batch.clear();
      }
      if (slots % 100 == 0) ::fdatasync(fd);
    });
    baseline_cpu = process_cpu_seconds() - c0;
    ::close(fd);
  }
  const LogRun paced = run_log(second, seconds, true);
  const LogRun fast = run_log(second, ctx.pick(2, 60, 300), false);

  const double pct = 100.0 * paced.cpu_s / seconds;
  const double base_pct = 100.0 * baseline_cpu / seconds;
  ctx.row("log CPU at the full rate of all four devices", pct, "% core",
          fmt::format("{} s in real time, {:.1f} kB/s raw + {} records/s", seconds,
                      static_cast<double>(raw_per_second) / 1e3, second.records.size()));
  ctx.row("baseline: raw bytes with write(2) alone", base_pct, "% core", "same pace");
  ctx.row("ratio log / baseline", base_pct > 0 ? pct / base_pct : 0.0, "x");
  ctx.row("log file growth", static_cast<double>(paced.file_bytes) / seconds / 1e3, "kB/s",
          "raw + JSON channels, uncompressed");
  ctx.row("log throughput, unpaced", ctx.pick(2, 60, 300) / fast.wall_s, "x real time",
          "the four devices' traffic, as fast as the log takes it");
  ctx.metric("acqlog_write_cpu_percent", pct);
  if (paced.dropped + fast.dropped > 0) ctx.note("items were dropped: the figures are too low");
}

CAVEMAP_BENCH(acqlog_read) {
  const std::size_t target = ctx.pick<std::size_t>(4 << 20, 64 << 20, 256 << 20);
  protocol::mcap::McapWriter w(protocol::mcap::WriterOptions{});
  const auto raw = w.add_channel(0, "/sonar/rx", "application/octet-stream", {});
  const auto json = w.add_channel(0, "/sonar/head_data", "json", {});
  protocol::ByteVector file;
  protocol::ByteVector payload(576, 0x5A);
  const std::string record(3000, 'x');
  std::uint64_t t = 1'700'000'000'000'000'000ULL;
  std::uint32_t seq = 0;
  while (w.position() < target) {
    for (int i = 0; i < 20; ++i) {
      w.write_message(raw, seq, t, t, payload);
      w.write_message(json, seq++, t, t, protocol::as_bytes(record));
      t += 50'000'000;
    }
    w.close_chunk();  // a chunk per 200 ms flush, as the daemon writes them
    const auto out = w.take_output();
    file.insert(file.end(), out.begin(), out.end());
  }
  w.finish();
  const auto out = w.take_output();
  file.insert(file.end(), out.begin(), out.end());

  struct Sum final : protocol::mcap::McapVisitor {
    void on_message(const protocol::mcap::MessageView& m, const protocol::mcap::Channel&,
                    const protocol::mcap::MessagePosition&) override {
      bytes += m.data.size();
    }
    std::uint64_t bytes = 0;
  } sum;
  const int reps = ctx.pick(1, 5, 5);
  double best = 1e9, best_crc = 1e9;
  volatile std::uint32_t sink = 0;
  for (int r = 0; r < reps; ++r) {
    best = std::min(best, bench::seconds([&] { (void)protocol::mcap::scan(file, sum); }));
    best_crc = std::min(best_crc, bench::seconds([&] { sink = protocol::mcap::crc32(file); }));
  }
  const double mb = static_cast<double>(file.size()) / 1e6;
  ctx.row("log read (linear scan, CRCs checked)", mb / best, "MB/s",
          fmt::format("{:.0f} MB in memory, 200 ms chunks", mb));
  ctx.row("baseline: zlib crc32 over the same bytes", mb / best_crc, "MB/s");
  ctx.row("ratio read / crc32", best_crc / best, "x");
  ctx.metric("acqlog_read_mb_per_s", mb / best);
}

// What an offer costs the event loop when the log's queue is full (the item is dropped and
// counted), against an offer the queue accepts: the acquisition log's promise that a stalled
// disk never stalls acquisition (docs/acquisition-log.md). Both offers copy the chunk first.
CAVEMAP_BENCH(acqlog_queue_full) {
  const int offers = ctx.pick(2000, 100000, 500000);
  const protocol::ByteVector chunk(1024, 0x55);
  const auto per_offer_ns = [&](std::size_t queue_bytes, std::uint64_t& dropped) {
    test::TempDir dir;
    boost::asio::io_context io;
    drivers::Bus bus;
    drivers::FanoutRawSink raw_sink;
    daemon::DaemonConfig config;
    daemon::ApiServer api(io, daemon::ApiConfig{}, nlohmann::json::object());
    daemon::WatchHub watch{api};
    daemon::AppContext context{io, config, bus, raw_sink, api, watch, [](std::string_view) {}};
    daemon::AcquisitionLogConfig lc;
    lc.queue_bytes = queue_bytes;
    lc.flush_interval = std::chrono::hours(1);  // the writer sleeps: nothing frees the queue
    lc.fsync_interval = std::chrono::hours(1);
    daemon::LogFileOptions fo;
    fo.directory = dir / "logs";
    fo.library = "bench";
    daemon::AcquisitionLog log(context, lc, fo);
    log.start();
    const protocol::RxTime t{1'000'000'000, 1'700'000'000'000'000'000};
    const double s = bench::seconds([&] {
      for (int i = 0; i < offers; ++i) log.on_raw("sonar", drivers::Direction::rx, t, chunk);
    });
    dropped = log.dropped_queue_full();
    log.stop();
    return s * 1e9 / offers;
  };
  std::uint64_t dropped_full = 0, dropped_open = 0;
  // A queue smaller than one chunk is full for every offer (and never wakes its writer); the
  // baseline's holds them all (2 GiB: more than twice what is offered, so its writer is not
  // woken either).
  const double accepted = per_offer_ns(std::size_t{2} << 30, dropped_open);
  const double full = per_offer_ns(512, dropped_full);
  ctx.row("offer into a full queue (dropped, counted)", full, "ns", "1 kB chunks");
  ctx.row("baseline: offer the queue accepts", accepted, "ns", "same chunks, writer asleep");
  ctx.row("ratio full / accepted", accepted > 0 ? full / accepted : 0.0, "x");
  ctx.metric("acqlog_queue_full_offer_ns", full);
  if (dropped_full != static_cast<std::uint64_t>(offers)) ctx.note("not every full offer dropped");
  if (dropped_open != 0) ctx.note("the baseline dropped offers");
}

}  // namespace cavemap::bench
