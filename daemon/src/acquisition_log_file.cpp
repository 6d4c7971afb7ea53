#include "cavemap/daemon/acquisition_log_file.hpp"

#include <fcntl.h>
#include <sys/statvfs.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <ctime>

#include <fmt/format.h>

#include "cavemap/daemon/storage_guard.hpp"
#include "cavemap/drivers/clock.hpp"
#include "cavemap/protocol/acqlog/channel_layout.hpp"
#include "cavemap/protocol/acqlog/record_schemas.hpp"
#include "cavemap/protocol/record_json.hpp"

namespace cavemap::daemon {
namespace {

namespace acqlog = protocol::acqlog;
using nlohmann::json;

std::string utc_stamp(std::int64_t utc_ns, bool compact) {
  const std::time_t secs = static_cast<std::time_t>(utc_ns / 1'000'000'000);
  std::tm tm{};
  ::gmtime_r(&secs, &tm);
  char buf[32];
  std::strftime(buf, sizeof buf, compact ? "%Y%m%dT%H%M%SZ" : "%Y-%m-%dT%H:%M:%SZ", &tm);
  return buf;
}

std::error_code write_all(int fd, protocol::Bytes data, std::uint64_t& written) {
  while (written < data.size()) {
    const ssize_t n = ::write(fd, data.data() + written, data.size() - written);
    if (n < 0) {
      if (errno == EINTR) continue;
      return {errno, std::generic_category()};
    }
    if (n == 0) return std::make_error_code(std::errc::io_error);
    written += static_cast<std::uint64_t>(n);
  }
  return {};
}

void fsync_directory(const std::filesystem::path& dir) {
  // The new file's directory entry must survive a power cut too.
  const int fd = ::open(dir.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (fd < 0) return;
  ::fsync(fd);
  ::close(fd);
}

std::uint64_t utc_u64(std::int64_t ns) {
  return ns < 0 ? 0 : static_cast<std::uint64_t>(ns);
}

}  // namespace

std::size_t item_cost(const LogItem& item) {
  constexpr std::size_t kOverhead = 96;  // the item, its queue node, the device name
  return std::visit(
      [](const auto& v) -> std::size_t {
        using T = std::decay_t<decltype(v)>;
        if constexpr (std::is_same_v<T, RawItem> || std::is_same_v<T, DerivedItem>) {
          return kOverhead + v.bytes.size();
        } else if constexpr (std::is_same_v<T, RecordItem>) {
          std::size_t extra = 0;
          if (const auto* p = std::get_if<protocol::SonarPing>(&v.record)) {
            extra = p->intensities.size();
          } else if (const auto* u = std::get_if<protocol::SonarBBUser>(&v.record)) {
            extra = u->payload.size();
          } else if (const auto* o = std::get_if<protocol::SonarOther>(&v.record)) {
            extra = o->payload.size();
          }
          return kOverhead + sizeof(protocol::Record) + extra;
        } else {
          return kOverhead + 512;
        }
      },
      item);
}

std::string item_topic(const LogItem& item) {
  return std::visit(
      [](const auto& v) -> std::string {
        using T = std::decay_t<decltype(v)>;
        if constexpr (std::is_same_v<T, RawItem>) {
          return acqlog::raw_topic(v.device, v.direction == drivers::Direction::rx
                                                 ? acqlog::RawDirection::rx
                                                 : acqlog::RawDirection::tx);
        } else if constexpr (std::is_same_v<T, RecordItem>) {
          return acqlog::record_topic(v.device, protocol::record_type_name(v.record));
        } else if constexpr (std::is_same_v<T, DerivedItem>) {
          return v.topic;
        } else {
          return std::string(acqlog::kEventsTopic);
        }
      },
      item);
}

std::uint64_t item_bytes(const LogItem& item) {
  return std::visit(
      [](const auto& v) -> std::uint64_t {
        using T = std::decay_t<decltype(v)>;
        if constexpr (std::is_same_v<T, RawItem> || std::is_same_v<T, DerivedItem>) {
          return v.bytes.size();
        }
        return 0;
      },
      item);
}

std::string_view to_string(LogState s) {
  return kLogStateNames.name(s);
}

LogFileWriter::LogFileWriter(LogFileOptions options, std::shared_ptr<spdlog::logger> log)
    : options_(std::move(options)), log_(std::move(log)), retry_delay_(options_.retry_interval) {
  daemon_start_utc_ = utc_stamp(drivers::now().utc_ns, false);
}

LogFileWriter::~LogFileWriter() {
  if (fd_ >= 0) ::close(fd_);
}

void LogFileWriter::start(Clock::time_point now) {
  next_space_check_ = now;
  check_space(now);
  if (snap_.state == LogState::starting) open_file("daemon start", now);
}

bool LogFileWriter::open_file(const std::string& reason, Clock::time_point now) {
  next_retry_ = now + options_.retry_interval;
  std::error_code ec;
  std::filesystem::create_directories(options_.directory, ec);
  if (ec) {
    enter_fault(ec.value(), "cannot create " + options_.directory.string(), now);
    return false;
  }
  const protocol::RxTime t = drivers::now();
  const std::string stamp = utc_stamp(t.utc_ns, true);
  std::filesystem::path path;
  int fd = -1;
  // Never overwrite: O_EXCL, and a suffix when a file of that second already exists.
  for (int n = 1; n < 1000 && fd < 0; ++n) {
    path = options_.directory / (n == 1 ? fmt::format("cavemap-{}.mcap", stamp)
                                        : fmt::format("cavemap-{}-{}.mcap", stamp, n));
    // Owner and group only: a log holds every byte of a survey (docs/install.md).
    fd = ::open(path.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0640);
    if (fd < 0 && errno != EEXIST) break;
  }
  if (fd < 0) {
    enter_fault(errno, "cannot create " + path.string(), now);
    return false;
  }
  fd_ = fd;
  durable_size_ = 0;
  durable_at_open_ = 0;
  opened_at_ = now;
  channels_.clear();
  schemas_.clear();
  writer_ = std::make_unique<protocol::mcap::McapWriter>(
      protocol::mcap::WriterOptions{"", options_.library, 1 << 20});
  snap_.file = path.string();
  snap_.file_bytes = 0;
  ++snap_.files_opened;

  {
    const std::string text = acqlog::event_json_schema();
    const auto id = writer_->add_schema(std::string(acqlog::kEventSchemaName),
                                        std::string(acqlog::kJsonSchemaEncoding),
                                        protocol::ByteVector(text.begin(), text.end()));
    schemas_[std::string(acqlog::kEventSchemaName)] = id;
    events_channel_ =
        writer_->add_channel(id, std::string(acqlog::kEventsTopic),
                             std::string(acqlog::kJsonEncoding), acqlog::events_channel_metadata());
  }
  for (const LogDevice& d : options_.devices) {
    channel_for({0, d.name, "rx"}, d.driver, d.link);
    channel_for({0, d.name, "tx"}, d.driver, d.link);
  }
  writer_->add_metadata(std::string(acqlog::kSessionMetadataName),
                        {{"daemon_start_utc", daemon_start_utc_},
                         {"file_index", std::to_string(file_index_)},
                         {"file_start_utc", utc_stamp(t.utc_ns, false)},
                         {"previous_file", previous_file_},
                         {"reason", reason},
                         {"library", options_.library}});
  ++file_index_;
  write_event({{"type", "log_start"},
               {"message", fmt::format("log file opened ({})", reason)},
               {"file", snap_.file},
               {"previous_file", previous_file_}});
  write_event({{"type", "config"}, {"config", options_.config}});
  snap_.state = LogState::recording;
  snap_.fault.clear();
  snap_.out_of_space = false;
  if (outage_) {
    const std::uint64_t lost = snap_.dropped_messages - outage_->dropped_at_start;
    write_event(
        {{"type", "log_resumed"},
         {"message", fmt::format("logging resumed after {:.0f} s; {} messages were lost "
                                 "({})",
                                 std::chrono::duration<double>(now - outage_->since).count(), lost,
                                 outage_->first)},
         {"dropped_messages", lost},
         {"outage_s", std::chrono::duration<double>(now - outage_->since).count()}});
  }
  flush();
  if (fd_ < 0) return false;  // the very first write failed
  durable_at_open_ = durable_size_;
  sync();
  fsync_directory(options_.directory);
  if (!outage_) log_->info("acquisition log: writing {} ({})", snap_.file, reason);
  return true;
}

std::uint16_t LogFileWriter::channel_for(const ChannelKey& key, const std::string& driver,
                                         const std::string& link) {
  if (auto it = channels_.find(key); it != channels_.end()) return it->second;
  std::uint16_t id = 0;
  if (key.kind == 0) {
    acqlog::RawChannelInfo info{
        key.device, key.sub == "rx" ? acqlog::RawDirection::rx : acqlog::RawDirection::tx, driver,
        link};
    id =
        writer_->add_channel(0, acqlog::raw_topic(key.device, info.direction),
                             std::string(acqlog::kRawEncoding), acqlog::raw_channel_metadata(info));
  } else if (key.kind == 2) {
    id = writer_->add_channel(0, key.device, std::string(acqlog::kRawEncoding),
                              acqlog::derived_channel_metadata(key.sub));
  } else {
    const std::string name = acqlog::record_schema_name(key.sub);
    auto s = schemas_.find(name);
    if (s == schemas_.end()) {
      const std::string text = acqlog::record_json_schema(key.sub);
      const auto sid = writer_->add_schema(name, std::string(acqlog::kJsonSchemaEncoding),
                                           protocol::ByteVector(text.begin(), text.end()));
      s = schemas_.emplace(name, sid).first;
    }
    id = writer_->add_channel(s->second, acqlog::record_topic(key.device, key.sub),
                              std::string(acqlog::kJsonEncoding),
                              acqlog::record_channel_metadata(key.device, key.sub));
  }
  channels_.emplace(key, id);
  return id;
}

std::uint16_t LogFileWriter::raw_channel(const std::string& device, drivers::Direction d) {
  return channel_for({0, device, d == drivers::Direction::rx ? "rx" : "tx"}, {}, {});
}

std::uint16_t LogFileWriter::derived_channel(const std::string& topic, const std::string& format) {
  return channel_for({2, topic, format}, {}, {});
}

std::uint16_t LogFileWriter::schema_channel(const DerivedItem& item) {
  const ChannelKey key{3, item.topic, item.schema_name};
  if (auto it = channels_.find(key); it != channels_.end()) return it->second;
  auto s = schemas_.find(item.schema_name);
  if (s == schemas_.end()) {
    const auto sid =
        writer_->add_schema(item.schema_name, std::string(acqlog::kJsonSchemaEncoding),
                            protocol::ByteVector(item.schema_text.begin(), item.schema_text.end()));
    s = schemas_.emplace(item.schema_name, sid).first;
  }
  const auto id = writer_->add_channel(s->second, item.topic, std::string(acqlog::kJsonEncoding),
                                       acqlog::derived_channel_metadata(item.format));
  channels_.emplace(key, id);
  return id;
}

std::uint16_t LogFileWriter::record_channel(const std::string& device, const std::string& type) {
  return channel_for({1, device, type}, {}, {});
}

void LogFileWriter::write(std::uint16_t channel, protocol::RxTime time, protocol::Bytes data) {
  // The per-topic sequence runs across the daemon's files and counts lost messages too, so a
  // gap shows a loss.
  std::uint32_t& seq = sequences_[writer_->channels()[channel - 1u].topic];
  writer_->write_message(channel, seq++, utc_u64(time.utc_ns), utc_u64(time.steady_ns), data);
  ++snap_.messages;
  ++pending_messages_;
}

void LogFileWriter::skip_sequence(const std::string& topic, std::uint64_t n) {
  sequences_[topic] += static_cast<std::uint32_t>(n);
}

void LogFileWriter::drop(const LogItem& item) {
  ++snap_.dropped_messages;
  snap_.dropped_bytes += item_bytes(item);
  ++sequences_[item_topic(item)];
}

void LogFileWriter::write_event(json event) {
  if (!writer_) return;
  const std::string text = event.dump(-1, ' ', false, json::error_handler_t::replace);
  write(events_channel_, drivers::now(), protocol::as_bytes(text));
}

void LogFileWriter::add(const LogItem& item) {
  if (!writer_) {
    drop(item);
    return;
  }
  pending_bytes_ += item_bytes(item);
  std::visit(
      [this](const auto& v) {
        using T = std::decay_t<decltype(v)>;
        if constexpr (std::is_same_v<T, RawItem>) {
          write(raw_channel(v.device, v.direction), v.time, v.bytes);
        } else if constexpr (std::is_same_v<T, DerivedItem>) {
          write(v.schema_name.empty() ? derived_channel(v.topic, v.format) : schema_channel(v),
                v.time, v.bytes);
        } else if constexpr (std::is_same_v<T, RecordItem>) {
          const std::string text =
              protocol::to_json(v.record).dump(-1, ' ', false, json::error_handler_t::replace);
          write(record_channel(v.device, protocol::record_type_name(v.record)),
                protocol::record_time(v.record), protocol::as_bytes(text));
        } else {
          const std::string text = v.event.dump(-1, ' ', false, json::error_handler_t::replace);
          write(events_channel_, v.time, protocol::as_bytes(text));
        }
      },
      item);
}

bool LogFileWriter::write_pending() {
  if (fd_ < 0 || !writer_) return false;
  const protocol::ByteVector out = writer_->take_output();
  std::uint64_t written = 0;
  if (const std::error_code ec = write_all(fd_, out, written)) {
    snap_.bytes_written += written;
    enter_fault(ec.value(), "cannot write " + snap_.file, Clock::now());
    return false;
  }
  durable_size_ += out.size();
  snap_.bytes_written += out.size();
  snap_.file_bytes = durable_size_;
  pending_messages_ = 0;
  pending_bytes_ = 0;
  return true;
}

void LogFileWriter::flush() {
  if (!writer_) return;
  writer_->close_chunk();
  if (!write_pending()) return;
  snap_.last_flush_utc_ns = drivers::now().utc_ns;
  // Data past the opening records is on its way to the disk: the outage is over.
  if (outage_ && durable_size_ > durable_at_open_ && durable_at_open_ > 0) {
    end_outage(Clock::now());
  }
}

void LogFileWriter::sync() {
  if (fd_ < 0) return;
  if (::fdatasync(fd_) != 0) {
    enter_fault(errno, "cannot sync " + snap_.file, Clock::now());
    return;
  }
  snap_.last_sync_utc_ns = drivers::now().utc_ns;
}

void LogFileWriter::enter_fault(int error, const std::string& what, Clock::time_point now) {
  // The outage began before what this fault cuts off: that is lost in it too.
  begin_outage(fmt::format("{}: {}", what, std::strerror(error)), now);
  if (fd_ >= 0) {
    // Cut a half-written batch back to the last record boundary: the file stays readable and
    // `cavemap log recover` can finish it.
    if (::ftruncate(fd_, static_cast<off_t>(durable_size_)) != 0) {
      log_->warn("acquisition log: cannot truncate {}: {}", snap_.file, std::strerror(errno));
    }
    ::close(fd_);
    fd_ = -1;
    if (durable_size_ <= durable_at_open_) {
      // No data of it reached the disk (a retry that failed at once): leave no file behind
      // that holds only its opening records.
      ::unlink(snap_.file.c_str());
    } else {
      previous_file_ = snap_.file;
    }
  }
  // What was handed to the writer but never reached the disk is lost, and counted so.
  snap_.messages -= pending_messages_;
  snap_.dropped_messages += pending_messages_;
  snap_.dropped_bytes += pending_bytes_;
  pending_messages_ = 0;
  pending_bytes_ = 0;
  writer_.reset();
  snap_.file.clear();
  snap_.state = LogState::fault;
  stop_what_ = what;
  stop_errno_ = error;
  snap_.out_of_space = error == ENOSPC || error == EDQUOT;
  if (snap_.out_of_space) {
    // Free space is watched every retry interval; a file is tried once there is room.
    next_retry_ = now + options_.retry_interval;
  } else {
    // A new file after a write error: less and less often while the error stays.
    next_retry_ = now + retry_delay_;
    retry_delay_ = std::min(retry_delay_ * 2, options_.retry_max);
  }
  describe_stop(now);
}

void LogFileWriter::begin_outage(const std::string& what, Clock::time_point now) {
  if (outage_) {
    log_->debug("acquisition log: still stopped: {}", what);
    return;
  }
  outage_ = Outage{now, snap_.dropped_messages, what, now};
  ++snap_.faults;
  log_->error(
      "acquisition log: LOGGING STOPPED: {}; everything is counted as lost until it "
      "resumes",
      what);
}

void LogFileWriter::end_outage(Clock::time_point now) {
  if (!outage_) return;
  const std::uint64_t lost = snap_.dropped_messages - outage_->dropped_at_start;
  log_->warn("acquisition log: resumed after {:.0f} s; {} messages were lost ({})",
             std::chrono::duration<double>(now - outage_->since).count(), lost, outage_->first);
  outage_.reset();
  retry_delay_ = options_.retry_interval;
}

void LogFileWriter::remind(Clock::time_point now) {
  if (!outage_ || now - outage_->reminded < options_.outage_reminder) return;
  outage_->reminded = now;
  log_->warn("acquisition log: still stopped after {:.0f} s; {} messages lost so far ({})",
             std::chrono::duration<double>(now - outage_->since).count(),
             snap_.dropped_messages - outage_->dropped_at_start, snap_.fault);
}

void LogFileWriter::describe_stop(Clock::time_point now) {
  const std::string free = snap_.free_bytes ? fmt::format("{} free", format_mib(*snap_.free_bytes))
                                            : "free space unknown";
  const auto wait = std::chrono::duration_cast<std::chrono::milliseconds>(
      std::max(next_retry_ - now, Clock::duration::zero()));
  if (snap_.state == LogState::fault) {
    snap_.fault =
        snap_.out_of_space
            ? fmt::format("LOGGING STOPPED: {}: {}; {}; resumes when {} are free", stop_what_,
                          std::strerror(stop_errno_), free, format_mib(resume_free_bytes()))
            : fmt::format("LOGGING STOPPED: {}: {}; {}; next try in {} ms", stop_what_,
                          std::strerror(stop_errno_), free, wait.count());
  } else if (snap_.state == LogState::paused) {
    snap_.fault = fmt::format(
        "LOGGING PAUSED: only {} for {} (min_free_mb is {}); resumes when {} "
        "are free",
        free, options_.directory.string(), format_mib(options_.min_free_bytes),
        format_mib(resume_free_bytes()));
  }
}

bool LogFileWriter::close_file(const std::string& reason) {
  if (!writer_) return true;
  write_event({{"type", "log_stop"}, {"message", reason}, {"file", snap_.file}});
  writer_->finish();
  if (!write_pending()) return false;
  sync();
  if (fd_ < 0) return false;
  ::close(fd_);
  fd_ = -1;
  writer_.reset();
  previous_file_ = snap_.file;
  log_->info("acquisition log: closed {} ({}, {})", snap_.file, format_mib(durable_size_), reason);
  snap_.file.clear();
  return true;
}

void LogFileWriter::rotate(const std::string& reason, Clock::time_point now) {
  if (snap_.state == LogState::stopped) return;
  if (writer_) close_file(reason);
  if (snap_.state == LogState::recording) open_file(reason, now);
}

void LogFileWriter::stop(const std::string& reason) {
  if (snap_.state == LogState::stopped) return;
  close_file(reason);
  snap_.state = LogState::stopped;
}

std::optional<std::uint64_t> LogFileWriter::free_space() const {
  struct statvfs s {};
  std::filesystem::path p = options_.directory;
  // The directory may not exist yet (or any more): ask its nearest existing parent.
  std::error_code ec;
  while (!p.empty() && !std::filesystem::exists(p, ec)) p = p.parent_path();
  if (p.empty() || ::statvfs(p.c_str(), &s) != 0) return std::nullopt;
  return static_cast<std::uint64_t>(s.f_bavail) * s.f_frsize;
}

std::uint64_t LogFileWriter::resume_free_bytes() const {
  // Hysteresis, so a disk hovering at the limit does not open a file every second; never less
  // than a megabyte, so a full disk is not retried on the few kilobytes a cut file gave back.
  return options_.min_free_bytes + std::max<std::uint64_t>(1 << 20, options_.min_free_bytes / 4);
}

void LogFileWriter::check_space(Clock::time_point now) {
  next_space_check_ = now + options_.retry_interval;
  snap_.free_bytes = free_space();
  if (!snap_.free_bytes) return;
  const std::uint64_t free = *snap_.free_bytes;
  if (free < options_.low_space_warn_bytes) {
    // The figure stays current; the journal and the log hear of it once.
    const bool first = snap_.warning.empty();
    snap_.warning =
        fmt::format("low disk space: {} free for {} (warning below {})", format_mib(free),
                    options_.directory.string(), format_mib(options_.low_space_warn_bytes));
    if (first) {
      log_->warn("acquisition log: {}", snap_.warning);
      write_event({{"type", "log_low_space"}, {"message", snap_.warning}, {"free_bytes", free}});
    }
  } else if (!snap_.warning.empty()) {
    log_->info("acquisition log: disk space is back ({} free)", format_mib(free));
    snap_.warning.clear();
  }
  if (options_.min_free_bytes > 0 && free < options_.min_free_bytes &&
      (snap_.state == LogState::recording || snap_.state == LogState::starting)) {
    // Stop while there is still room for a clean end: the file gets its summary.
    const std::string why =
        fmt::format("only {} free for {} (min_free_mb is {})", format_mib(free),
                    options_.directory.string(), format_mib(options_.min_free_bytes));
    if (close_file("paused: " + why) || snap_.state != LogState::fault) {
      begin_outage("paused: " + why, now);
      snap_.state = LogState::paused;
      snap_.out_of_space = true;
    }
    next_retry_ = now + options_.retry_interval;
  }
  if (snap_.state == LogState::paused || snap_.state == LogState::fault) describe_stop(now);
}

void LogFileWriter::tick(Clock::time_point now) {
  if (snap_.state == LogState::stopped) return;
  if (now >= next_space_check_) check_space(now);
  if (snap_.state == LogState::recording && writer_) {
    if (writer_->position() >= options_.rotate_bytes) {
      rotate(fmt::format("rotation at {}", format_mib(writer_->position())), now);
    } else if (now - opened_at_ >= options_.rotate_interval) {
      rotate(fmt::format("rotation after {} s", options_.rotate_interval.count()), now);
    }
    return;
  }
  if (snap_.state != LogState::fault && snap_.state != LogState::paused) return;
  remind(now);
  // Free space is looked at every retry interval; a file is tried only when there is room.
  const auto free = snap_.free_bytes;
  if (snap_.out_of_space && free && *free < resume_free_bytes()) return;
  if (now < next_retry_) return;
  open_file(outage_ ? "resumed after: " + outage_->first : "resumed", now);
}

}  // namespace cavemap::daemon
