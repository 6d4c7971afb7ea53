#include "cavemap/daemon/acquisition_log.hpp"

#include <fmt/format.h>

#include "cavemap/daemon/config.hpp"
#include "cavemap/drivers/clock.hpp"
#include "cavemap/protocol/common/log.hpp"
#include "cavemap/protocol/record_json.hpp"

#ifndef CAVEMAP_VERSION
#define CAVEMAP_VERSION "0.0.0"
#endif

namespace cavemap::daemon {
namespace {

LogFileOptions options_from(const DaemonConfig& config) {
  const AcquisitionLogConfig& a = config.acquisition_log;
  LogFileOptions o;
  o.directory = a.directory.is_absolute() ? a.directory : config.state_dir / a.directory;
  o.rotate_bytes = a.rotate_bytes;
  o.rotate_interval = a.rotate_interval;
  o.low_space_warn_bytes = a.low_space_warn_bytes;
  o.min_free_bytes = a.min_free_bytes;
  o.library = "cavemapd " CAVEMAP_VERSION;
  o.config = config.source;
  for (const drivers::DeviceConfig& d : config.devices) {
    o.devices.push_back({d.name, d.driver, d.describe_link()});
  }
  return o;
}

std::optional<double> age_s(const std::optional<std::int64_t>& utc_ns) {
  if (!utc_ns) return std::nullopt;
  return static_cast<double>(drivers::now().utc_ns - *utc_ns) / 1e9;
}

}  // namespace

AcquisitionLog::AcquisitionLog(AppContext& context)
    : AcquisitionLog(context, context.config.acquisition_log, options_from(context.config)) {}

AcquisitionLog::AcquisitionLog(AppContext& context, AcquisitionLogConfig config,
                               LogFileOptions file_options)
    : context_(context),
      config_(std::move(config)),
      file_options_(std::move(file_options)),
      log_(log::get("log")) {}

AcquisitionLog::~AcquisitionLog() {
  stop();
}

void AcquisitionLog::start() {
  if (!config_.enabled || running_) return;
  running_ = true;
  context_.raw_sink.add(*this);
  subscription_ =
      context_.bus.subscribe([this](std::string_view device, const protocol::Record& record) {
        if (const auto* e = std::get_if<protocol::DeviceEvent>(&record)) {
          push(EventItem{e->time, protocol::to_json(record)});
        } else if (config_.decoded) {
          push(RecordItem{std::string(device), record});
        }
      });
  writer_ = std::thread([this] { run_writer(); });
  started_once_ = true;
  for (DerivedItem& item : before_start_) push(std::move(item));
  before_start_.clear();
}

void AcquisitionLog::stop() {
  if (!running_) return;
  running_ = false;
  if (subscription_) context_.bus.unsubscribe(*subscription_);
  subscription_.reset();
  {
    std::lock_guard lock(mutex_);
    stop_requested_ = true;
  }
  wake_.notify_one();
  // Synchronous by the Component contract: the last data is on the disk when this returns.
  if (writer_.joinable()) writer_.join();
}

void AcquisitionLog::reopen_files() {
  if (!running_) return;
  {
    std::lock_guard lock(mutex_);
    rotate_requested_ = true;
  }
  wake_.notify_one();
}

void AcquisitionLog::on_raw(std::string_view device, drivers::Direction direction,
                            protocol::RxTime time, protocol::Bytes bytes) {
  if (!running_ || bytes.empty()) return;
  push(RawItem{std::string(device), direction, time,
               protocol::ByteVector(bytes.begin(), bytes.end())});
}

void AcquisitionLog::log_derived(std::string_view topic, std::string_view format,
                                 protocol::RxTime time, protocol::ByteVector bytes) {
  if (bytes.empty()) return;
  DerivedItem item{std::string(topic), std::string(format), time, std::move(bytes), {}, {}};
  hand_over(std::move(item));
}

void AcquisitionLog::log_json(std::string_view topic, std::string_view schema_name,
                              std::string_view schema_text, protocol::RxTime time,
                              std::string_view json) {
  if (json.empty()) return;
  hand_over(DerivedItem{std::string(topic), std::string(schema_name), time,
                        protocol::ByteVector(json.begin(), json.end()), std::string(schema_name),
                        schema_text});
}

void AcquisitionLog::hand_over(DerivedItem item) {
  if (running_) {
    push(std::move(item));
  } else if (!started_once_ && before_start_.size() < kMaxBeforeStart) {
    // Known before the log starts (a configured anchor is announced while the components are
    // made): kept, and written first when it starts.
    before_start_.push_back(std::move(item));
  }
}

void AcquisitionLog::push(LogItem item) {
  const std::size_t cost = item_cost(item);
  bool wake = false;
  {
    std::lock_guard lock(mutex_);
    if (queued_bytes_ + cost > config_.queue_bytes) {
      // The writer is behind (a disk that stalls): lose this, count it, never wait.
      dropped_queue_.fetch_add(1, std::memory_order_relaxed);
      if (const auto* raw = std::get_if<RawItem>(&item)) {
        dropped_queue_bytes_.fetch_add(raw->bytes.size(), std::memory_order_relaxed);
      }
      return;
    }
    queued_bytes_ += cost;
    queue_.push_back(std::move(item));
    queue_high_water_ = std::max(queue_high_water_.load(), queued_bytes_);
    // Normally the writer wakes on its flush timer; wake it early when the queue fills.
    wake = queued_bytes_ > config_.queue_bytes / 2;
  }
  accepted_.fetch_add(1, std::memory_order_relaxed);
  if (wake) wake_.notify_one();
}

void AcquisitionLog::run_writer() {
  using Clock = LogFileWriter::Clock;
  LogFileWriter file(file_options_, log_);
  auto now = Clock::now();
  file.start(now);
  publish_snapshot(file.snapshot());
  auto next_flush = now + config_.flush_interval;
  auto next_sync = now + config_.fsync_interval;
  std::uint64_t dropped_reported = 0;
  std::deque<LogItem> batch;
  while (true) {
    bool stop = false;
    bool rotate = false;
    {
      std::unique_lock lock(mutex_);
      wake_.wait_until(lock, std::min(next_flush, next_sync), [&] {
        return stop_requested_ || rotate_requested_ || queued_bytes_ > config_.queue_bytes / 2;
      });
      batch.swap(queue_);
      queued_bytes_ = 0;
      stop = stop_requested_;
      rotate = std::exchange(rotate_requested_, false);
    }
    for (const LogItem& item : batch) file.add(item);
    batch.clear();
    if (const std::uint64_t dropped = dropped_queue_.load(); dropped != dropped_reported) {
      file.add(EventItem{drivers::now(),
                         {{"type", "log_dropped"},
                          {"message", fmt::format("queue full: {} items dropped before the "
                                                  "writer caught up",
                                                  dropped - dropped_reported)},
                          {"dropped_messages", dropped - dropped_reported}}});
      log_->warn("acquisition log: queue full, {} items dropped", dropped - dropped_reported);
      dropped_reported = dropped;
    }
    now = Clock::now();
    if (stop) {
      file.stop("daemon stopping");
      publish_snapshot(file.snapshot());
      return;
    }
    if (rotate) file.rotate("SIGHUP", now);
    if (now >= next_flush) {
      file.flush();
      next_flush = now + config_.flush_interval;
    }
    if (now >= next_sync) {
      file.sync();
      next_sync = now + config_.fsync_interval;
    }
    file.tick(now);
    publish_snapshot(file.snapshot());
  }
}

void AcquisitionLog::publish_snapshot(const LogFileSnapshot& s) {
  std::lock_guard lock(snapshot_mutex_);
  snapshot_ = s;
}

LogFileSnapshot AcquisitionLog::snapshot() const {
  std::lock_guard lock(snapshot_mutex_);
  return snapshot_;
}

std::optional<nlohmann::json> AcquisitionLog::status() const {
  if (!config_.enabled) return nlohmann::json{{"state", "disabled"}};
  const LogFileSnapshot s = snapshot();
  std::size_t queued = 0;
  {
    std::lock_guard lock(mutex_);
    queued = queued_bytes_;
  }
  nlohmann::json j = {
      {"state", std::string(to_string(s.state))},
      {"directory", file_options_.directory.string()},
      {"file", s.file},
      {"file_bytes", s.file_bytes},
      {"files", s.files_opened},
      {"messages", s.messages},
      {"bytes_written", s.bytes_written},
      {"queue_bytes", queued},
      {"queue_limit_bytes", config_.queue_bytes},
      {"queue_high_water_bytes", queue_high_water_.load()},
      {"dropped_queue_full", dropped_queue_.load()},
      {"dropped_while_stopped", s.dropped_messages},
      {"dropped_messages", dropped_queue_.load() + s.dropped_messages},
      {"faults", s.faults},
      {"fault", s.fault.empty() ? nlohmann::json() : nlohmann::json(s.fault)},
      {"warning", s.warning.empty() ? nlohmann::json() : nlohmann::json(s.warning)}};
  if (s.free_bytes) j["free_bytes"] = *s.free_bytes;
  if (auto a = age_s(s.last_flush_utc_ns)) j["last_flush_age_s"] = *a;
  if (auto a = age_s(s.last_sync_utc_ns)) j["last_sync_age_s"] = *a;
  return j;
}

std::string AcquisitionLog::status_line() const {
  if (!config_.enabled) return "log disabled";
  const LogFileSnapshot s = snapshot();
  if (!s.fault.empty()) return "LOG " + s.fault;
  std::string line =
      fmt::format("log {} {:.1f} MB", to_string(s.state), static_cast<double>(s.file_bytes) / 1e6);
  if (!s.warning.empty()) line += " (" + s.warning + ")";
  return line;
}

}  // namespace cavemap::daemon
