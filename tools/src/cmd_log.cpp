// cavemap log info LOG: channels, message counts, time span, gaps, and whether the file is
// complete; cavemap log recover FILE: finish a file a crash left without its summary.

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <map>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "cavemap/protocol/acqlog/channel_layout.hpp"
#include "cavemap/protocol/acqlog/mcap_reader.hpp"
#include "cavemap/protocol/acqlog/mcap_recover.hpp"
#include "log_time.hpp"
#include "mapped_file.hpp"
#include "subcommands.hpp"

#ifndef CAVEMAP_VERSION
#define CAVEMAP_VERSION "0.0.0"
#endif

namespace cavemap::tools {
namespace {

using nlohmann::json;
namespace mcap = protocol::mcap;

struct InfoOptions {
  std::string file;
  double gap_s = 2.0;
  bool json = false;
};

struct RecoverOptions {
  std::string file;
  std::string output;
};

struct ChannelStats {
  std::uint64_t messages = 0;
  std::uint64_t bytes = 0;
  std::uint64_t first = 0;
  std::uint64_t last = 0;
  std::uint64_t missing_sequence = 0;  // messages the sequence numbers say never arrived
  std::uint32_t last_sequence = 0;
  std::vector<std::pair<std::uint64_t, std::uint64_t>> gaps;  // (from, to), the first few
  std::uint64_t gap_count = 0;
};

class InfoVisitor final : public mcap::McapVisitor {
 public:
  explicit InfoVisitor(std::uint64_t gap_ns) : gap_ns_(gap_ns) {}
  void on_message(const mcap::MessageView& m, const mcap::Channel&,
                  const mcap::MessagePosition&) override {
    ChannelStats& c = channels[m.channel_id];
    if (c.messages == 0) {
      c.first = m.log_time;
    } else {
      if (m.log_time > c.last && m.log_time - c.last > gap_ns_) {
        ++c.gap_count;
        if (c.gaps.size() < 10) c.gaps.emplace_back(c.last, m.log_time);
      }
      if (m.sequence > c.last_sequence + 1) c.missing_sequence += m.sequence - c.last_sequence - 1;
    }
    c.last = std::max(c.last, m.log_time);
    c.last_sequence = m.sequence;
    ++c.messages;
    c.bytes += m.data.size();
    if (messages == 0 || m.log_time < start) start = m.log_time;
    end = std::max(end, m.log_time);
    ++messages;
  }
  std::map<std::uint16_t, ChannelStats> channels;
  std::uint64_t messages = 0;
  std::uint64_t start = 0;
  std::uint64_t end = 0;

 private:
  std::uint64_t gap_ns_;
};

int run_info(const InfoOptions& o) {
  auto file = MappedFile::open(o.file);
  if (!file) throw CommandError(file.error());
  InfoVisitor v(static_cast<std::uint64_t>(o.gap_s * 1e9));
  auto scanned = mcap::scan(file->bytes(), v);
  if (!scanned) throw CommandError(fmt::format("{}: {}", o.file, scanned.error().message));
  const mcap::ScanResult& s = *scanned;
  std::optional<mcap::Summary> summary;
  std::string summary_error;
  if (s.complete) {
    auto sum = mcap::read_summary(file->bytes());
    if (sum) {
      summary = std::move(*sum);
    } else {
      summary_error = sum.error().message;
    }
  }

  json out = {{"file", o.file},
              {"bytes", s.file_size},
              {"library", s.header ? s.header->library : ""},
              {"complete", s.complete},
              {"truncated", s.truncated},
              {"messages", v.messages},
              {"chunks", s.chunks},
              {"bad_chunks", s.bad_chunks},
              {"issues", s.issue_count}};
  if (v.messages > 0) {
    out["start"] = format_utc(v.start);
    out["end"] = format_utc(v.end);
    out["duration_s"] = static_cast<double>(v.end - v.start) / 1e9;
  }
  if (summary) {
    out["indexed"] = !summary->chunk_indexes.empty();
    out["summary_crc_ok"] = summary->crc_ok;
    if (summary->statistics) {
      out["statistics_agree"] = summary->statistics->message_count == v.messages;
    }
  } else if (!summary_error.empty()) {
    out["summary_error"] = summary_error;
  }
  json channels = json::array();
  for (const auto& [id, ch] : s.channels) {
    const ChannelStats stats = v.channels.count(id) ? v.channels.at(id) : ChannelStats{};
    json c = {{"id", id},
              {"topic", ch.topic},
              {"encoding", ch.message_encoding},
              {"messages", stats.messages},
              {"bytes", stats.bytes},
              {"missing_sequence", stats.missing_sequence},
              {"gaps", stats.gap_count}};
    if (stats.messages > 0) {
      c["first"] = format_utc(stats.first);
      c["last"] = format_utc(stats.last);
    }
    json gaps = json::array();
    for (const auto& [from, to] : stats.gaps) {
      gaps.push_back({{"from", format_utc(from)},
                      {"to", format_utc(to)},
                      {"seconds", static_cast<double>(to - from) / 1e9}});
    }
    c["gap_list"] = std::move(gaps);
    channels.push_back(std::move(c));
  }
  out["channels"] = std::move(channels);
  json issues = json::array();
  for (const auto& i : s.issues) issues.push_back({{"offset", i.offset}, {"message", i.message}});
  out["issue_list"] = std::move(issues);

  if (o.json) {
    std::printf("%s\n", out.dump().c_str());
    return 0;
  }
  std::printf("%s: %llu bytes, written by %s\n", o.file.c_str(),
              static_cast<unsigned long long>(s.file_size),
              s.header ? s.header->library.c_str() : "?");
  if (s.complete) {
    std::printf("state:     complete%s\n",
                summary ? (summary->crc_ok ? ", indexed, summary CRC ok" : ", SUMMARY CRC BAD")
                        : (", summary unreadable: " + summary_error).c_str());
  } else {
    std::printf(
        "state:     UNFINISHED (no footer: a crash or power loss); readable up to byte "
        "%llu; `cavemap log recover %s` completes it\n",
        static_cast<unsigned long long>(s.good_end), o.file.c_str());
  }
  if (v.messages > 0) {
    std::printf("time span: %s .. %s (%.3f s)\n", format_utc(v.start).c_str(),
                format_utc(v.end).c_str(), static_cast<double>(v.end - v.start) / 1e9);
  }
  std::printf("messages:  %llu in %llu chunks\n", static_cast<unsigned long long>(v.messages),
              static_cast<unsigned long long>(s.chunks));
  std::printf("\n  %-28s %-26s %10s %12s %6s %8s\n", "topic", "encoding", "messages", "bytes",
              "gaps", "missing");
  for (const auto& c : out["channels"]) {
    std::printf("  %-28s %-26s %10llu %12llu %6llu %8llu\n", c["topic"].get<std::string>().c_str(),
                c["encoding"].get<std::string>().c_str(), c["messages"].get<unsigned long long>(),
                c["bytes"].get<unsigned long long>(), c["gaps"].get<unsigned long long>(),
                c["missing_sequence"].get<unsigned long long>());
  }
  bool any_gap = false;
  for (const auto& c : out["channels"]) {
    for (const auto& g : c["gap_list"]) {
      if (!any_gap) std::printf("\ngaps longer than %.1f s:\n", o.gap_s);
      any_gap = true;
      std::printf("  %-28s %8.3f s  %s .. %s\n", c["topic"].get<std::string>().c_str(),
                  g["seconds"].get<double>(), g["from"].get<std::string>().c_str(),
                  g["to"].get<std::string>().c_str());
    }
  }
  if (!s.issues.empty()) {
    std::printf("\n%llu issues:\n", static_cast<unsigned long long>(s.issue_count));
    for (const auto& i : s.issues) {
      std::printf("  at %llu: %s\n", static_cast<unsigned long long>(i.offset), i.message.c_str());
    }
  }
  return 0;
}

void write_file(int fd, protocol::Bytes data, std::uint64_t offset, const std::string& name) {
  std::uint64_t done = 0;
  while (done < data.size()) {
    const ssize_t n =
        ::pwrite(fd, data.data() + done, data.size() - done, static_cast<off_t>(offset + done));
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) throw CommandError(fmt::format("{}: write failed: {}", name, std::strerror(errno)));
    done += static_cast<std::uint64_t>(n);
  }
}

int run_recover(const RecoverOptions& o) {
  auto file = MappedFile::open(o.file);
  if (!file) throw CommandError(file.error());
  auto plan = mcap::plan_recovery(file->bytes(), "cavemap log recover " CAVEMAP_VERSION);
  if (!plan) throw CommandError(fmt::format("{}: {}", o.file, plan.error().message));
  for (const auto& i : plan->issues) {
    std::fprintf(stderr, "%s: at %llu: %s\n", o.file.c_str(),
                 static_cast<unsigned long long>(i.offset), i.message.c_str());
  }
  if (plan->already_complete) {
    std::printf("%s is complete already; nothing to do\n", o.file.c_str());
    return 0;
  }
  std::string target = o.file;
  if (!o.output.empty()) {
    // A new file: never overwrite anything.
    const int fd = ::open(o.output.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0644);
    if (fd < 0) {
      throw CommandError(fmt::format("{}: cannot create: {}", o.output, std::strerror(errno)));
    }
    write_file(fd, file->bytes().first(static_cast<std::size_t>(plan->keep_bytes)), 0, o.output);
    write_file(fd, plan->tail, plan->keep_bytes, o.output);
    const bool synced = ::fsync(fd) == 0;
    ::close(fd);
    if (!synced) throw CommandError(fmt::format("{}: fsync failed", o.output));
    target = o.output;
  } else {
    file->close();
    // In place: only the torn tail (an incomplete record nobody can read) is cut.
    const int fd = ::open(o.file.c_str(), O_WRONLY | O_CLOEXEC);
    if (fd < 0) {
      throw CommandError(
          fmt::format("{}: cannot open for writing: {}", o.file, std::strerror(errno)));
    }
    if (::ftruncate(fd, static_cast<off_t>(plan->keep_bytes)) != 0) {
      ::close(fd);
      throw CommandError(fmt::format("{}: cannot truncate: {}", o.file, std::strerror(errno)));
    }
    write_file(fd, plan->tail, plan->keep_bytes, o.file);
    const bool synced = ::fsync(fd) == 0;
    ::close(fd);
    if (!synced) throw CommandError(fmt::format("{}: fsync failed", o.file));
  }
  std::printf(
      "%s: recovered %llu messages in %llu chunks; dropped a torn tail of %llu bytes; rebuilt "
      "%llu message indexes%s\n",
      target.c_str(), static_cast<unsigned long long>(plan->messages),
      static_cast<unsigned long long>(plan->chunks),
      static_cast<unsigned long long>(plan->dropped_bytes),
      static_cast<unsigned long long>(plan->rebuilt_message_indexes),
      plan->bad_chunks > 0
          ? fmt::format("; {} damaged chunks kept as they were, left out of the index",
                        plan->bad_chunks)
                .c_str()
          : "");
  return 0;
}

}  // namespace

void add_log(CLI::App& app, Action& action) {
  auto* log = app.add_subcommand("log", "inspect and repair acquisition logs (MCAP)");
  log->require_subcommand(1);

  auto* info = log->add_subcommand("info", "channels, message counts, time span, gaps");
  auto io = std::make_shared<InfoOptions>();
  info->add_option("log", io->file, "acquisition log (.mcap)")->required();
  info->add_option("--gap", io->gap_s, "report silences longer than this on a channel (s)")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  info->add_flag("--json", io->json, "one JSON object instead of text");
  info->callback([&action, io] { action = [io] { return run_info(*io); }; });

  auto* recover = log->add_subcommand(
      "recover", "finish a log a crash left without its summary (in place, or into -o OUT)");
  auto ro = std::make_shared<RecoverOptions>();
  recover->add_option("file", ro->file, "unfinished acquisition log (.mcap)")->required();
  recover->add_option("-o,--output", ro->output,
                      "write the complete file here instead (must not exist)");
  recover->callback([&action, ro] { action = [ro] { return run_recover(*ro); }; });
}

}  // namespace cavemap::tools
