#pragma once
// The acquisition log component (docs/acquisition-log.md): every byte every device sends or
// is sent, every decoded record and every daemon event, into MCAP files in the state
// directory.
//
// The event loop only copies: on_raw and the bus handler put items on a bounded queue (bytes
// beyond the bound are dropped and counted, never waited for). A writer thread of its own
// encodes them, writes on the flush interval, fsyncs on the sync interval, rotates, and rides
// out a full or unwritable disk (LogFileWriter); STATUS shows what it is doing.

#include <atomic>
#include <condition_variable>
#include <deque>
#include <memory>
#include <mutex>
#include <thread>

#include <spdlog/logger.h>

#include "cavemap/daemon/acquisition_log_config.hpp"
#include "cavemap/daemon/acquisition_log_file.hpp"
#include "cavemap/daemon/component.hpp"
#include "cavemap/drivers/bus.hpp"
#include "cavemap/drivers/raw_sink.hpp"

namespace cavemap::daemon {

class AcquisitionLog final : public Component, public drivers::RawSink {
 public:
  explicit AcquisitionLog(AppContext& context);
  // For tests and tools: explicit settings instead of the daemon config's.
  AcquisitionLog(AppContext& context, AcquisitionLogConfig config, LogFileOptions file_options);
  ~AcquisitionLog() override;

  [[nodiscard]] std::string_view name() const override { return "log"; }
  void start() override;
  void stop() override;
  void reopen_files() override;
  [[nodiscard]] std::optional<nlohmann::json> status() const override;
  [[nodiscard]] std::string status_line() const override;

  // drivers::RawSink: called on the event loop for every chunk read or written.
  void on_raw(std::string_view device, drivers::Direction direction, protocol::RxTime time,
              protocol::Bytes bytes) override;

  // Data the daemon derived (the placed rays), on `topic` with `format` metadata. Event loop.
  void log_derived(std::string_view topic, std::string_view format, protocol::RxTime time,
                   protocol::ByteVector bytes);

  // A JSON message of a well-known schema (Foxglove's, docs/viewer.md) on a derived channel of
  // its own: encoding json, the schema as JSON Schema. `schema_text` has static storage.
  // Event loop.
  void log_json(std::string_view topic, std::string_view schema_name, std::string_view schema_text,
                protocol::RxTime time, std::string_view json);
  [[nodiscard]] bool enabled() const { return config_.enabled; }
  [[nodiscard]] const AcquisitionLogConfig& config() const { return config_; }

  // Items accepted and dropped (queue full) so far.
  [[nodiscard]] std::uint64_t accepted() const { return accepted_.load(); }
  [[nodiscard]] std::uint64_t dropped_queue_full() const { return dropped_queue_.load(); }
  [[nodiscard]] LogFileSnapshot snapshot() const;

 private:
  void push(LogItem item);
  void hand_over(DerivedItem item);
  void run_writer();
  void publish_snapshot(const LogFileSnapshot& s);

  AppContext& context_;
  AcquisitionLogConfig config_;
  LogFileOptions file_options_;
  std::shared_ptr<spdlog::logger> log_;
  std::optional<drivers::Bus::SubscriptionId> subscription_;
  bool running_ = false;
  bool started_once_ = false;
  // Derived items handed over before start() (event loop only; bounded).
  static constexpr std::size_t kMaxBeforeStart = 64;
  std::vector<DerivedItem> before_start_;

  // Event loop -> writer thread.
  mutable std::mutex mutex_;
  std::condition_variable wake_;
  std::deque<LogItem> queue_;
  std::size_t queued_bytes_ = 0;
  bool stop_requested_ = false;
  bool rotate_requested_ = false;
  std::atomic<std::uint64_t> accepted_{0};
  std::atomic<std::uint64_t> dropped_queue_{0};
  std::atomic<std::uint64_t> dropped_queue_bytes_{0};
  std::atomic<std::size_t> queue_high_water_{0};

  // Writer thread -> status.
  mutable std::mutex snapshot_mutex_;
  LogFileSnapshot snapshot_;

  std::thread writer_;
};

}  // namespace cavemap::daemon
