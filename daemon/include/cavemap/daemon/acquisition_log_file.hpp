#pragma once
// The disk side of the acquisition log: one MCAP file at a time in the log directory, named by
// its UTC start time, never overwriting; rotation by size and age; write(2) on flush, fdatasync
// on sync; free-space watch; faults (disk full, unwritable) that cost the log, never the daemon.
//
// Used only by the log's writer thread (docs/acquisition-log.md): every call may block on the
// disk. Not thread-safe; snapshot() is copied out by the owner under its own lock.

#include <chrono>
#include <cstdint>
#include <filesystem>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <tuple>
#include <variant>
#include <vector>

#include <spdlog/logger.h>
#include <nlohmann/json.hpp>

#include "cavemap/drivers/raw_sink.hpp"
#include "cavemap/protocol/acqlog/mcap_writer.hpp"
#include "cavemap/protocol/common/enum_names.hpp"
#include "cavemap/protocol/records.hpp"

namespace cavemap::daemon {

// What the event loop hands to the writer thread.
struct RawItem {
  std::string device;
  drivers::Direction direction = drivers::Direction::rx;
  protocol::RxTime time;
  protocol::ByteVector bytes;
};
struct RecordItem {
  std::string device;
  protocol::Record record;
};
struct EventItem {
  protocol::RxTime time;
  nlohmann::json event;  // an object with "type"
};
// Data the daemon derived, on a channel of its own (e.g. /map/rays).
struct DerivedItem {
  std::string topic;
  std::string format;  // the channel's "format" metadata
  protocol::RxTime time;
  protocol::ByteVector bytes;
  // Set for JSON messages of a well-known schema (Foxglove's): the channel is then json with
  // this JSON Schema, instead of octet-stream. The text has static storage.
  std::string schema_name;
  std::string_view schema_text;
};
using LogItem = std::variant<RawItem, RecordItem, EventItem, DerivedItem>;
// About what an item holds in memory, for the queue's bound.
[[nodiscard]] std::size_t item_cost(const LogItem& item);
// The topic an item is logged on (docs/acquisition-log.md, "Channels").
[[nodiscard]] std::string item_topic(const LogItem& item);
// The device bytes an item carries (raw and derived items), for the loss counts.
[[nodiscard]] std::uint64_t item_bytes(const LogItem& item);

// A device known from the configuration: its channels exist from the start of every file.
struct LogDevice {
  std::string name;
  std::string driver;
  std::string link;
};

struct LogFileOptions {
  std::filesystem::path directory;
  std::uint64_t rotate_bytes = std::uint64_t{1} << 30;
  std::chrono::seconds rotate_interval{3600};
  std::uint64_t low_space_warn_bytes = 0;
  std::uint64_t min_free_bytes = 0;
  std::string library;    // MCAP Header.library, "cavemapd 0.1.0"
  nlohmann::json config;  // logged at the start of every file
  std::vector<LogDevice> devices;
  // How often a paused or faulted log checks the disk again (free space: every time; a new
  // file after a write error: this, doubling to retry_max while the error stays).
  std::chrono::milliseconds retry_interval{1000};
  std::chrono::milliseconds retry_max{30000};
  // While logging stays stopped, the journal hears about it again this often, not more.
  std::chrono::seconds outage_reminder{60};
};

enum class LogState : std::uint8_t { starting, recording, paused, fault, stopped, count_ };
inline constexpr EnumNames<LogState, 5> kLogStateNames{{{
    {LogState::starting, "starting"},
    {LogState::recording, "recording"},
    {LogState::paused, "paused"},
    {LogState::fault, "fault"},
    {LogState::stopped, "stopped"},
}}};
static_assert(kLogStateNames.names_each_value_once(static_cast<std::size_t>(LogState::count_)));
[[nodiscard]] std::string_view to_string(LogState s);

struct LogFileSnapshot {
  LogState state = LogState::starting;
  std::string file;  // the file being written, empty when none
  std::uint64_t file_bytes = 0;
  std::uint64_t files_opened = 0;
  std::uint64_t messages = 0;          // in files since start (what a fault cut is not)
  std::uint64_t bytes_written = 0;     // to disk since start
  std::uint64_t dropped_messages = 0;  // lost while paused or faulted, or cut by a fault
  std::uint64_t dropped_bytes = 0;     // device bytes of those
  bool out_of_space = false;           // paused for low space, or stopped by a full disk
  std::string fault;                   // why nothing is being written, loudly
  std::string warning;                 // low space, before it becomes a fault
  std::optional<std::uint64_t> free_bytes;
  std::optional<std::int64_t> last_flush_utc_ns;
  std::optional<std::int64_t> last_sync_utc_ns;
  std::uint64_t faults = 0;  // outages: each pause or stop until logging resumes counts once
};

class LogFileWriter {
 public:
  using Clock = std::chrono::steady_clock;

  LogFileWriter(LogFileOptions options, std::shared_ptr<spdlog::logger> log);
  ~LogFileWriter();
  LogFileWriter(const LogFileWriter&) = delete;
  LogFileWriter& operator=(const LogFileWriter&) = delete;

  // Opens the first file (or records why it cannot).
  void start(Clock::time_point now);
  // Encodes one item into the open file's current chunk; counted as dropped when no file is
  // open (paused or faulted).
  void add(const LogItem& item);
  // Closes the chunk and writes everything pending: it is in the page cache after this.
  void flush();
  // fdatasync: on the disk after this.
  void sync();
  // Rotation by size and age, free-space checks, retries after a fault. Call often.
  void tick(Clock::time_point now);
  // Finishes the current file and starts the next one (SIGHUP, rotation).
  void rotate(const std::string& reason, Clock::time_point now);
  // Finishes the current file; nothing is written after this.
  void stop(const std::string& reason);
  // `n` messages on `topic` were lost before they reached the writer (its queue was full):
  // their sequence numbers are skipped, so the gap shows in the file.
  void skip_sequence(const std::string& topic, std::uint64_t n);

  [[nodiscard]] const LogFileSnapshot& snapshot() const { return snap_; }

 private:
  struct ChannelKey {
    int kind;  // 0 raw, 1 record, 2 derived (device = topic, sub = format), 3 derived JSON
    std::string device;
    std::string sub;  // "rx"/"tx" or the record type
    friend bool operator<(const ChannelKey& a, const ChannelKey& b) {
      return std::tie(a.kind, a.device, a.sub) < std::tie(b.kind, b.device, b.sub);
    }
  };

  // One stretch of time in which nothing is logged, from the first pause or fault until a
  // new file holds data again: one fault, one count of what was lost, one journal error.
  struct Outage {
    Clock::time_point since;
    std::uint64_t dropped_at_start = 0;
    std::string first;  // what stopped logging
    Clock::time_point reminded;
  };

  bool open_file(const std::string& reason, Clock::time_point now);
  // Writes the footer and closes; false if the disk refused (the file is left unfinished).
  bool close_file(const std::string& reason);
  bool write_pending();
  void enter_fault(int error, const std::string& what, Clock::time_point now);
  void begin_outage(const std::string& what, Clock::time_point now);
  void end_outage(Clock::time_point now);
  void remind(Clock::time_point now);
  void drop(const LogItem& item);
  // The fault or pause message with the current free space.
  void describe_stop(Clock::time_point now);
  void write_event(nlohmann::json event);
  std::uint16_t channel_for(const ChannelKey& key, const std::string& driver,
                            const std::string& link);
  std::uint16_t raw_channel(const std::string& device, drivers::Direction d);
  std::uint16_t record_channel(const std::string& device, const std::string& type);
  std::uint16_t derived_channel(const std::string& topic, const std::string& format);
  std::uint16_t schema_channel(const DerivedItem& item);
  void write(std::uint16_t channel, protocol::RxTime time, protocol::Bytes data);
  std::optional<std::uint64_t> free_space() const;
  void check_space(Clock::time_point now);
  [[nodiscard]] std::uint64_t resume_free_bytes() const;

  LogFileOptions options_;
  std::shared_ptr<spdlog::logger> log_;
  LogFileSnapshot snap_;

  int fd_ = -1;
  std::unique_ptr<protocol::mcap::McapWriter> writer_;
  std::uint64_t durable_size_ = 0;  // bytes of the file fully written (a record boundary)
  Clock::time_point opened_at_{};
  std::string previous_file_;
  std::map<ChannelKey, std::uint16_t> channels_;
  std::uint16_t events_channel_ = 0;
  std::map<std::string, std::uint16_t> schemas_;
  std::map<std::string, std::uint32_t> sequences_;  // per topic, across the daemon's files
  std::string daemon_start_utc_;
  std::uint64_t file_index_ = 0;

  Clock::time_point next_retry_{};
  Clock::time_point next_space_check_{};
  std::chrono::milliseconds retry_delay_{};
  std::optional<Outage> outage_;
  std::string stop_what_;  // what stopped logging now ("cannot write FILE"), for the message
  int stop_errno_ = 0;
  // Messages (and device bytes) handed to the writer since the last write reached the disk: a
  // fault cuts them, and they are lost.
  std::uint64_t pending_messages_ = 0;
  std::uint64_t pending_bytes_ = 0;
  std::uint64_t durable_at_open_ = 0;  // the file's size once its opening records were written
};

}  // namespace cavemap::daemon
