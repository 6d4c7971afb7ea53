// cavemap replay LOG --pty-dir DIR: hardware in the loop from an acquisition log. One
// pseudo-terminal per device channel, at DIR/<device>, carrying the bytes exactly as they
// were received, at the recorded pace (scaled by --speed). A cavemapd whose devices point at
// those paths runs unmodified. What the daemon writes back (e.g. sonar commands) is read and
// shown, never fed back into the replay.
//
// The pace comes from the monotonic receive times (publish_time, docs/acquisition-log.md), so
// an NTP step during the recording does not distort it; --from/--to select by UTC.

#include <sched.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <csignal>
#include <cstdio>
#include <cstring>
#include <map>
#include <memory>

#include <fmt/format.h>
#include <boost/asio/io_context.hpp>
#include <boost/asio/signal_set.hpp>
#include <boost/asio/steady_timer.hpp>

#include "cavemap/protocol/acqlog/channel_layout.hpp"
#include "cavemap/protocol/acqlog/mcap_reader.hpp"
#include "cavemap/sim/pty_endpoint.hpp"
#include "log_time.hpp"
#include "mapped_file.hpp"
#include "subcommands.hpp"

namespace cavemap::tools {
namespace {

namespace mcap = protocol::mcap;
namespace acqlog = protocol::acqlog;
using Clock = std::chrono::steady_clock;

struct ReplayOptions {
  std::string log;
  std::string pty_dir;
  double speed = 1.0;
  std::string from;
  std::string to;
  bool loop = false;
  double start_after_s = 2.0;
  double linger_s = 1.0;
  std::vector<std::string> devices;
  bool quiet = false;
  bool realtime = false;
};

struct Piece {
  std::size_t device = 0;
  std::uint64_t utc = 0;
  std::uint64_t pace = 0;  // ns on the clock that paces the replay
  protocol::Bytes data;
};

class Loader final : public mcap::McapVisitor {
 public:
  explicit Loader(const std::vector<std::string>& only) : only_(only) {}
  void on_channel(const mcap::Channel& c) override {
    const auto info = acqlog::raw_channel_info(c);
    if (!info || info->direction != acqlog::RawDirection::rx) return;
    if (!only_.empty() && std::find(only_.begin(), only_.end(), info->device) == only_.end()) {
      return;
    }
    if (info->device.empty() || info->device.size() > acqlog::kMaxDeviceNameBytes ||
        info->device.find('/') != std::string::npos || info->device == "." ||
        info->device == "..") {
      return;  // not a name we can make a path of
    }
    auto it = std::find(devices.begin(), devices.end(), info->device);
    std::size_t index = static_cast<std::size_t>(it - devices.begin());
    if (it == devices.end()) devices.push_back(info->device);
    const auto meta = c.metadata.find(std::string(acqlog::kMetaPublishTime));
    const bool monotonic =
        meta != c.metadata.end() && meta->second == acqlog::kPublishTimeIsMonotonic;
    channels_[c.id] = {index, monotonic};
  }
  void on_message(const mcap::MessageView& m, const mcap::Channel&,
                  const mcap::MessagePosition&) override {
    const auto it = channels_.find(m.channel_id);
    if (it == channels_.end() || m.data.empty()) return;
    pieces.push_back({it->second.device, m.log_time,
                      it->second.monotonic ? m.publish_time : m.log_time, m.data});
  }
  std::vector<std::string> devices;
  std::vector<Piece> pieces;

 private:
  struct Route {
    std::size_t device;
    bool monotonic;
  };
  const std::vector<std::string>& only_;
  std::map<std::uint16_t, Route> channels_;
};

class Replayer {
 public:
  Replayer(const ReplayOptions& o, std::vector<std::string> devices, std::vector<Piece> pieces)
      : o_(o),
        devices_(std::move(devices)),
        pieces_(std::move(pieces)),
        timer_(io_),
        signals_(io_, SIGINT, SIGTERM),
        progress_(isatty(STDOUT_FILENO) != 0 && !o.quiet) {}

  int run() {
    const std::filesystem::path dir(o_.pty_dir);
    std::error_code ec;
    std::filesystem::create_directories(dir, ec);
    if (ec) throw CommandError(fmt::format("{}: cannot create: {}", dir.string(), ec.message()));
    received_.assign(devices_.size(), 0);
    for (std::size_t i = 0; i < devices_.size(); ++i) {
      auto ep = sim::PtyEndpoint::create(io_, {dir / devices_[i], 0, std::size_t{64} << 20});
      if (!ep) {
        throw CommandError(fmt::format("{}: cannot create a pty: {}", (dir / devices_[i]).string(),
                                       ep.error().message()));
      }
      (*ep)->on_receive([this, i](protocol::Bytes bytes, protocol::RxTime) {
        received_[i] += bytes.size();
        if (!o_.quiet) {
          std::printf("%s%s <- %zu bytes from the host: %s\n", progress_ ? "\r\033[K" : "",
                      devices_[i].c_str(), bytes.size(), protocol::hex_dump(bytes, 24).c_str());
          std::fflush(stdout);
        }
      });
      std::printf("%s -> %s\n", (*ep)->path().c_str(), (*ep)->slave_name().c_str());
      endpoints_.push_back(std::move(*ep));
    }
    std::fflush(stdout);
    signals_.async_wait([this](boost::system::error_code e, int) {
      if (e) return;
      interrupted_ = true;
      io_.stop();
    });
    begin(Clock::now() + std::chrono::duration_cast<Clock::duration>(
                             std::chrono::duration<double>(o_.start_after_s)));
    io_.run();
    if (progress_) std::printf("\r\033[K");
    std::uint64_t sent = 0;
    for (const auto& ep : endpoints_) sent += ep->bytes_written();
    std::printf("replayed %llu bytes (%zu pieces%s) to %zu devices%s\n",
                static_cast<unsigned long long>(sent), sent_pieces_,
                loops_ > 0 ? fmt::format(", {} loops", loops_).c_str() : "", devices_.size(),
                interrupted_ ? ", interrupted" : "");
    for (std::size_t i = 0; i < devices_.size(); ++i) {
      if (received_[i] > 0) {
        std::printf("  %s: the host wrote %llu bytes back (shown, not replayed)\n",
                    devices_[i].c_str(), static_cast<unsigned long long>(received_[i]));
      }
    }
    return interrupted_ ? 130 : 0;
  }

 private:
  void begin(Clock::time_point t0) {
    t0_ = t0;
    next_ = 0;
    schedule();
  }

  [[nodiscard]] Clock::time_point due(std::size_t i) const {
    const double offset_ns = static_cast<double>(pieces_[i].pace - pieces_.front().pace) / o_.speed;
    return t0_ + std::chrono::duration_cast<Clock::duration>(
                     std::chrono::nanoseconds(static_cast<std::int64_t>(offset_ns)));
  }

  void schedule() {
    if (next_ >= pieces_.size()) return finish_pass();
    timer_.expires_at(due(next_));
    timer_.async_wait([this](boost::system::error_code ec) {
      if (ec) return;
      const auto now = Clock::now();
      while (next_ < pieces_.size() && due(next_) <= now) {
        const Piece& p = pieces_[next_++];
        endpoints_[p.device]->write(p.data);
        ++sent_pieces_;
      }
      show_progress(now);
      schedule();
    });
  }

  void show_progress(Clock::time_point now) {
    if (!progress_ || now < next_progress_) return;
    next_progress_ = now + std::chrono::milliseconds(500);
    const double total = static_cast<double>(pieces_.back().pace - pieces_.front().pace) / 1e9;
    const double at =
        next_ == 0 ? 0.0
                   : static_cast<double>(pieces_[next_ - 1].pace - pieces_.front().pace) / 1e9;
    std::printf("\r\033[Kreplay %s  %.1f / %.1f s  %3.0f%%",
                format_utc(pieces_[next_ - 1].utc).c_str(), at, total,
                total > 0 ? 100.0 * at / total : 100.0);
    std::fflush(stdout);
  }

  void finish_pass() {
    if (o_.loop && !interrupted_) {
      ++loops_;
      begin(Clock::now());
      return;
    }
    // Give the host time to read what is still in flight before the ptys close.
    linger_until_ = Clock::now() + std::chrono::duration_cast<Clock::duration>(
                                       std::chrono::duration<double>(o_.linger_s));
    wait_drained();
  }

  void wait_drained() {
    bool drained = true;
    for (const auto& ep : endpoints_) drained = drained && ep->backlog() == 0;
    if (drained && Clock::now() >= linger_until_) {
      io_.stop();
      return;
    }
    timer_.expires_after(std::chrono::milliseconds(20));
    timer_.async_wait([this](boost::system::error_code ec) {
      if (!ec) wait_drained();
    });
  }

  const ReplayOptions& o_;
  std::vector<std::string> devices_;
  std::vector<Piece> pieces_;
  boost::asio::io_context io_;
  boost::asio::steady_timer timer_;
  boost::asio::signal_set signals_;
  std::vector<std::unique_ptr<sim::PtyEndpoint>> endpoints_;
  std::vector<std::uint64_t> received_;
  Clock::time_point t0_{};
  Clock::time_point linger_until_{};
  Clock::time_point next_progress_{};
  std::size_t next_ = 0;
  std::size_t sent_pieces_ = 0;
  std::size_t loops_ = 0;
  bool interrupted_ = false;
  bool progress_ = false;
};

int run_replay(const ReplayOptions& o) {
  if (!(o.speed > 0.0)) throw CommandError("--speed must be greater than 0");
  auto file = MappedFile::open(o.log);
  if (!file) throw CommandError(file.error());
  Loader loader(o.devices);
  auto scanned = mcap::scan(file->bytes(), loader);
  if (!scanned) throw CommandError(fmt::format("{}: {}", o.log, scanned.error().message));
  if (!scanned->complete) {
    std::fprintf(stderr, "cavemap replay: %s is unfinished; replaying what it holds\n",
                 o.log.c_str());
  }
  if (loader.devices.empty()) {
    throw CommandError(fmt::format("{}: no device byte channels (/<device>/rx){}", o.log,
                                   o.devices.empty() ? "" : " for the devices asked for"));
  }
  std::vector<Piece> pieces = std::move(loader.pieces);
  std::stable_sort(pieces.begin(), pieces.end(),
                   [](const Piece& a, const Piece& b) { return a.pace < b.pace; });
  if (!pieces.empty() && (!o.from.empty() || !o.to.empty())) {
    std::uint64_t start = pieces.front().utc;
    for (const Piece& p : pieces) start = std::min(start, p.utc);
    auto bound = [&](const std::string& text, const char* what) {
      const auto t = parse_time_spec(text, start);
      if (!t) {
        throw CommandError(
            fmt::format("{} {}: not seconds from the start ([[h:]m:]s) nor a UTC "
                        "time (2026-01-31T12:00:00Z)",
                        what, text));
      }
      return *t;
    };
    const std::uint64_t from = o.from.empty() ? 0 : bound(o.from, "--from");
    const std::uint64_t to = o.to.empty() ? UINT64_MAX : bound(o.to, "--to");
    if (to < from) throw CommandError("--to is before --from");
    std::erase_if(pieces, [&](const Piece& p) { return p.utc < from || p.utc > to; });
  }
  if (pieces.empty())
    throw CommandError(fmt::format("{}: no bytes to replay in that range", o.log));
  if (o.realtime) {
    // Pacing to a millisecond on a busy machine needs the scheduler's help; the replay sleeps
    // between pieces, so a real-time priority costs the rest of the machine next to nothing.
    sched_param p{};
    p.sched_priority = 10;
    if (::sched_setscheduler(0, SCHED_FIFO, &p) != 0) {
      std::fprintf(stderr, "cavemap replay: --realtime: %s (pacing at normal priority)\n",
                   std::strerror(errno));
    }
  }
  Replayer replayer(o, std::move(loader.devices), std::move(pieces));
  return replayer.run();
}

}  // namespace

void add_replay(CLI::App& app, Action& action) {
  auto* cmd = app.add_subcommand(
      "replay", "replay an acquisition log's device bytes through pseudo-terminals");
  auto o = std::make_shared<ReplayOptions>();
  cmd->add_option("log", o->log, "acquisition log (.mcap)")->required();
  cmd->add_option("--pty-dir", o->pty_dir, "where the symlinks DIR/<device> go")->required();
  cmd->add_option("--speed", o->speed, "pace factor: 2 = twice as fast")->capture_default_str();
  cmd->add_option("--from", o->from, "start at T: seconds from the log's start, or a UTC time");
  cmd->add_option("--to", o->to, "stop at T (same forms as --from)");
  cmd->add_flag("--loop", o->loop, "start over at the end, until interrupted");
  cmd->add_option("--start-after", o->start_after_s,
                  "seconds between creating the ptys and the first byte (time for a daemon to "
                  "open them)")
      ->capture_default_str()
      ->check(CLI::NonNegativeNumber);
  cmd->add_option("--linger", o->linger_s, "seconds the ptys stay open after the last byte")
      ->capture_default_str()
      ->check(CLI::NonNegativeNumber);
  cmd->add_option("--device", o->devices, "replay only these devices (repeatable)");
  cmd->add_flag("-q,--quiet", o->quiet, "do not show what the host writes back");
  cmd->add_flag("--realtime", o->realtime,
                "pace at real-time priority (SCHED_FIFO; needs root or CAP_SYS_NICE)");
  cmd->callback([&action, o] { action = [o] { return run_replay(*o); }; });
}

}  // namespace cavemap::tools
