// cavemap log info LOG: channels, message counts, time span, gaps, damage, and whether the file
// is complete; cavemap log recover FILE: a complete copy of a file a crash left without its
// summary or that damage made unreadable as a whole, the original kept.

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

  json damaged = json::array();
  for (const auto& d : s.damaged) {
    damaged.push_back({{"offset", d.offset}, {"length", d.length}, {"why", d.why}});
  }
  json out = {{"file", o.file},
              {"bytes", s.file_size},
              {"library", s.header ? s.header->library : ""},
              {"complete", s.complete},
              {"truncated", s.truncated},
              {"messages", v.messages},
              {"chunks", s.chunks},
              {"bad_chunks", s.bad_chunks},
              {"damaged_regions", s.damaged_count},
              {"damaged_bytes", s.damaged_bytes},
              {"damaged", std::move(damaged)},
              {"restored_channels", s.restored_channels},
              {"summary_messages", s.summary_messages ? json(*s.summary_messages) : json()},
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
  if (s.damaged_count > 0) {
    std::printf("DAMAGED:   %llu region%s unreadable (%llu bytes, the first at offset %llu: %s)",
                static_cast<unsigned long long>(s.damaged_count), s.damaged_count == 1 ? "" : "s",
                static_cast<unsigned long long>(s.damaged_bytes),
                static_cast<unsigned long long>(s.damaged.front().offset),
                s.damaged.front().why.c_str());
    if (s.summary_messages && *s.summary_messages > v.messages) {
      std::printf("; %llu of the %llu messages the summary counts are in them",
                  static_cast<unsigned long long>(*s.summary_messages - v.messages),
                  static_cast<unsigned long long>(*s.summary_messages));
    }
    std::printf("; everything else reads; `cavemap log recover %s` writes a copy without them\n",
                o.file.c_str());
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

void write_all(int fd, protocol::Bytes data, const std::string& name) {
  std::uint64_t done = 0;
  while (done < data.size()) {
    const ssize_t n = ::write(fd, data.data() + done, data.size() - done);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) throw CommandError(fmt::format("{}: write failed: {}", name, std::strerror(errno)));
    done += static_cast<std::uint64_t>(n);
  }
}

void fsync_directory_of(const std::filesystem::path& file) {
  const std::filesystem::path dir = file.has_parent_path() ? file.parent_path() : ".";
  const int fd = ::open(dir.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (fd < 0) return;
  ::fsync(fd);
  ::close(fd);
}

// Writes the plan's pieces into a new file (never over an existing one) and syncs it.
void write_recovered(const std::string& path, protocol::Bytes input,
                     const mcap::RecoveryPlan& plan) {
  const int fd = ::open(path.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0640);
  if (fd < 0) throw CommandError(fmt::format("{}: cannot create: {}", path, std::strerror(errno)));
  try {
    for (const mcap::RecoveryPiece& p : plan.pieces) {
      write_all(fd,
                p.bytes.empty() ? input.subspan(static_cast<std::size_t>(p.offset),
                                                static_cast<std::size_t>(p.length))
                                : protocol::Bytes(p.bytes),
                path);
    }
    if (::fsync(fd) != 0) throw CommandError(fmt::format("{}: fsync failed", path));
  } catch (...) {
    ::close(fd);
    ::unlink(path.c_str());
    throw;
  }
  ::close(fd);
}

// Reads the written file back: complete, undamaged, every planned message in it.
void verify_recovered(const std::string& path, const mcap::RecoveryPlan& plan) {
  auto file = MappedFile::open(path);
  if (!file) throw CommandError(file.error());
  const auto s = mcap::scan(file->bytes());
  std::string wrong;
  if (!s) {
    wrong = s.error().message;
  } else if (!s->complete || s->damaged_count != 0 || s->messages != plan.messages) {
    wrong = fmt::format("it reads back {}, {} damaged regions, {} messages of {}",
                        s->complete ? "complete" : "unfinished", s->damaged_count, s->messages,
                        plan.messages);
  }
  if (!wrong.empty()) {
    ::unlink(path.c_str());
    throw CommandError(
        fmt::format("{}: the recovered file failed its check ({}); nothing was "
                    "changed",
                    path, wrong));
  }
}

// The name the original keeps beside the recovered file: FILE.orig, or FILE.orig-2, ...
std::string free_name(const std::string& base) {
  for (int n = 1; n < 1000; ++n) {
    std::string name = n == 1 ? base : fmt::format("{}-{}", base, n);
    std::error_code ec;
    if (!std::filesystem::exists(std::filesystem::symlink_status(name, ec))) return name;
  }
  throw CommandError(fmt::format("{}: too many earlier copies", base));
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
  // Never in place: the recovered file is written and checked beside the original, which is
  // then kept (as FILE.orig, unless -o names a new file for the result).
  const bool in_place = o.output.empty();
  const std::string written = in_place ? free_name(o.file + ".recovering") : o.output;
  write_recovered(written, file->bytes(), *plan);
  verify_recovered(written, *plan);
  std::string kept_as;
  if (in_place) {
    kept_as = free_name(o.file + ".orig");
    // A second name for the original first, so that no moment leaves it without one.
    if (::link(o.file.c_str(), kept_as.c_str()) != 0 &&
        ::rename(o.file.c_str(), kept_as.c_str()) != 0) {
      const std::string why = std::strerror(errno);
      ::unlink(written.c_str());
      throw CommandError(fmt::format("{}: cannot keep the original as {}: {}; nothing was changed",
                                     o.file, kept_as, why));
    }
    if (::rename(written.c_str(), o.file.c_str()) != 0) {
      throw CommandError(
          fmt::format("{}: cannot put the recovered file in place: {} (it is {}, "
                      "the original {})",
                      o.file, std::strerror(errno), written, kept_as));
    }
    fsync_directory_of(o.file);
  } else {
    fsync_directory_of(o.output);
  }
  const std::string target = in_place ? o.file : o.output;
  std::printf("%s: recovered %llu messages in %llu chunks", target.c_str(),
              static_cast<unsigned long long>(plan->messages),
              static_cast<unsigned long long>(plan->chunks));
  if (plan->torn_tail_bytes > 0) {
    std::printf("; dropped a torn tail of %llu bytes",
                static_cast<unsigned long long>(plan->torn_tail_bytes));
  }
  std::printf("; rebuilt %llu message indexes",
              static_cast<unsigned long long>(plan->rebuilt_message_indexes));
  if (!plan->damaged.empty()) {
    std::printf("; skipped %zu damaged region%s (%llu bytes)", plan->damaged.size(),
                plan->damaged.size() == 1 ? "" : "s",
                static_cast<unsigned long long>(plan->damaged_bytes));
  }
  if (plan->restored_channels > 0) {
    std::printf("; restored %llu channel definitions from the summary",
                static_cast<unsigned long long>(plan->restored_channels));
  }
  std::printf("\n");
  for (const auto& d : plan->damaged) {
    std::printf("  skipped %llu bytes at offset %llu: %s\n",
                static_cast<unsigned long long>(d.length),
                static_cast<unsigned long long>(d.offset), d.why.c_str());
  }
  if (plan->summary_messages && *plan->summary_messages > plan->messages) {
    std::printf("  the file's summary counts %llu messages: %llu were in the damaged regions\n",
                static_cast<unsigned long long>(*plan->summary_messages),
                static_cast<unsigned long long>(*plan->summary_messages - plan->messages));
  }
  if (in_place) std::printf("  the original is kept as %s\n", kept_as.c_str());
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
      "recover",
      "complete a log a crash left unfinished or damage broke: the result replaces FILE and the "
      "original is kept as FILE.orig (or the result goes to -o OUT)");
  auto ro = std::make_shared<RecoverOptions>();
  recover->add_option("file", ro->file, "unfinished or damaged acquisition log (.mcap)")
      ->required();
  recover->add_option("-o,--output", ro->output,
                      "write the complete file here instead and leave FILE as it is (must not "
                      "exist)");
  recover->callback([&action, ro] { action = [ro] { return run_recover(*ro); }; });
}

}  // namespace cavemap::tools
