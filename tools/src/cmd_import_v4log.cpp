// cavemap import-v4log FILE.V4LOG -o OUT.mcap: a SeaNet Pro recording as an acquisition log.
//
// Each record's SeaNet packet, rebuilt by the V4LOG reader (docs/protocols/seanet.md §13), becomes
// one message on /sonar/rx with driver "seanet", exactly as if cavemapd had read it from the head:
// `cavemap decode`, `cavemap replay` and `cavemap log info` then work on old SeaNet Pro dives
// unchanged. Times: log_time is the record's TDateTime as UTC; a V4LOG has no monotonic clock, so
// publish_time is the same UTC value (the channel metadata says so). The file's header fields
// and its settings text go into a Metadata record ("cavemap.v4log").

#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <fmt/format.h>

#include "cavemap/protocol/acqlog/channel_layout.hpp"
#include "cavemap/protocol/acqlog/mcap_writer.hpp"
#include "cavemap/protocol/seanet/v4log.hpp"
#include "mapped_file.hpp"
#include "subcommands.hpp"

namespace cavemap::tools {
namespace {

namespace v4log = protocol::seanet::v4log;
namespace mcap = protocol::mcap;
namespace acqlog = protocol::acqlog;

struct ImportOptions {
  std::string input;
  std::string output;
  bool force = false;
};

// The settings region is Windows text (CP-1252 in the known files); MCAP strings are UTF-8.
// Bytes 0x80..0xFF are carried as the Latin-1 code points of the same number, so nothing is
// lost (the exact CP-1252 glyphs of 0x80..0x9F are not needed: the text is ASCII registry keys).
std::string latin1_to_utf8(std::string_view text) {
  std::string out;
  out.reserve(text.size());
  for (const char ch : text) {
    const auto c = static_cast<unsigned char>(ch);
    if (c < 0x80) {
      out.push_back(static_cast<char>(c));
    } else {
      out.push_back(static_cast<char>(0xC0 | (c >> 6)));
      out.push_back(static_cast<char>(0x80 | (c & 0x3F)));
    }
  }
  return out;
}

class Importer final : public v4log::Sink {
 public:
  Importer(mcap::McapWriter& writer, std::string link) : writer_(writer) {
    acqlog::RawChannelInfo info{"sonar", acqlog::RawDirection::rx, "seanet", std::move(link)};
    mcap::StringMap meta = acqlog::raw_channel_metadata(info);
    meta[std::string(acqlog::kMetaPublishTime)] =
        "UTC ns (imported: a V4LOG has no monotonic clock)";
    channel_ = writer_.add_channel(0, acqlog::raw_topic("sonar", acqlog::RawDirection::rx),
                                   std::string(acqlog::kRawEncoding), std::move(meta));
  }
  void on_header(const v4log::Header& h) override { header_ = h; }
  void on_settings(std::string_view text) override { settings_ = latin1_to_utf8(text); }
  void on_record(const v4log::Record& r) override {
    const auto t = static_cast<std::uint64_t>(r.time.utc_ns < 0 ? 0 : r.time.utc_ns);
    writer_.write_message(channel_, sequence_++, t, t, r.packet);
    ++records_;
  }
  [[nodiscard]] mcap::StringMap metadata(const std::string& source) const {
    mcap::StringMap m = {{"source", source}, {"settings", settings_}};
    if (header_) {
      m["magic"] = header_->magic;
      m["version"] = std::to_string(header_->version);
      m["scan_lines"] = std::to_string(header_->scan_lines);
      m["log_open_tdatetime"] = fmt::format("{:.9f}", header_->log_open);
      m["log_close_tdatetime"] = fmt::format("{:.9f}", header_->log_close);
    }
    return m;
  }
  [[nodiscard]] std::uint64_t records() const { return records_; }

 private:
  mcap::McapWriter& writer_;
  std::uint16_t channel_ = 0;
  std::uint32_t sequence_ = 0;
  std::uint64_t records_ = 0;
  std::optional<v4log::Header> header_;
  std::string settings_;
};

void write_out(const std::filesystem::path& path, const protocol::ByteVector& bytes) {
  // Beside the target, then renamed: an interrupted import leaves no half file under its name.
  const std::filesystem::path tmp = path.string() + ".part";
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    if (!out) throw CommandError(fmt::format("{}: cannot create", tmp.string()));
    out.write(reinterpret_cast<const char*>(bytes.data()),
              static_cast<std::streamsize>(bytes.size()));
    out.flush();
    if (!out) throw CommandError(fmt::format("{}: write failed (disk full?)", tmp.string()));
  }
  std::error_code ec;
  std::filesystem::rename(tmp, path, ec);
  if (ec)
    throw CommandError(
        fmt::format("{}: cannot rename to {}: {}", tmp.string(), path.string(), ec.message()));
}

int run_import(const ImportOptions& o) {
  if (std::filesystem::exists(o.output) && !o.force) {
    throw CommandError(fmt::format("{} exists (--force replaces it)", o.output));
  }
  auto file = MappedFile::open(o.input);
  if (!file) throw CommandError(file.error());
  mcap::McapWriter writer(mcap::WriterOptions{"", "cavemap import-v4log", 1 << 20});
  Importer importer(writer, "v4log:" + std::filesystem::path(o.input).filename().string());
  v4log::Parser parser;
  const protocol::Bytes all = file->bytes();
  // In 1 MiB pieces: the parser is incremental, and this keeps its buffer small.
  constexpr std::size_t kPiece = 1 << 20;
  std::optional<std::string> damage;
  for (std::size_t at = 0; at < all.size() && !damage; at += kPiece) {
    const auto n = std::min(kPiece, all.size() - at);
    if (auto fed = parser.feed(all.subspan(at, n), importer); !fed) damage = fed.error().message;
  }
  auto summary = parser.finish();
  if (!damage && !summary) damage = summary.error().message;
  // A damaged recording is still a dive that cannot be repeated: keep every record read before
  // the damage, and say where it stopped. Nothing read at all is an error.
  if (damage && importer.records() == 0) {
    throw CommandError(fmt::format("{}: {}", o.input, *damage));
  }
  writer.add_metadata("cavemap.v4log", importer.metadata(o.input));
  writer.finish();
  write_out(o.output, writer.take_output());
  const v4log::Summary& s = parser.summary();
  std::printf("%s: %llu SeaNet packets (%u scanlines, %u config records) from %s\n",
              o.output.c_str(), static_cast<unsigned long long>(importer.records()),
              s.scanline_records, s.config_records, o.input.c_str());
  for (const auto& note : s.notes) std::printf("  note: %s\n", note.c_str());
  if (damage) {
    std::fprintf(
        stderr, "cavemap import-v4log: warning: %s: %s; imported the %llu records before it\n",
        o.input.c_str(), damage->c_str(), static_cast<unsigned long long>(importer.records()));
  }
  return 0;
}

}  // namespace

void add_import_v4log(CLI::App& app, Action& action) {
  auto* cmd = app.add_subcommand(
      "import-v4log", "turn a SeaNet Pro .V4LOG recording into an acquisition log (.mcap)");
  auto o = std::make_shared<ImportOptions>();
  cmd->add_option("input", o->input, "the .V4LOG file")->required();
  cmd->add_option("-o,--output", o->output, "the acquisition log to write (.mcap)")->required();
  cmd->add_flag("--force", o->force, "replace the output file if it exists");
  cmd->callback([&action, o] { action = [o] { return run_import(*o); }; });
}

}  // namespace cavemap::tools
