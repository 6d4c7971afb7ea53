#include "cavemap/protocol/acqlog/mcap_reader.hpp"

#include <algorithm>

#include <fmt/format.h>

namespace cavemap::protocol::mcap {
namespace {

bool starts_with_magic(Bytes file) {
  return file.size() >= kMagic.size() && std::equal(kMagic.begin(), kMagic.end(), file.begin());
}

class NullVisitor final : public McapVisitor {};

class Scanner {
 public:
  Scanner(Bytes file, McapVisitor& visitor, const ScanOptions& options, ScanResult& result)
      : file_(file), v_(visitor), options_(options), r_(result) {}

  void run() {
    std::uint64_t offset = kMagic.size();
    bool first = true;
    while (true) {
      const LexResult lex = next_record(file_, offset);
      if (lex.status == LexStatus::end) {
        r_.truncated = true;  // a complete file never ends without Data End and a Footer
        return;
      }
      if (lex.status == LexStatus::truncated || lex.status == LexStatus::zero_fill) {
        r_.truncated = true;
        if (lex.status == LexStatus::zero_fill) {
          issue(offset,
                fmt::format("zero bytes from offset {} on: the data section stops here", offset));
        }
        return;
      }
      const RecordView& rec = lex.record;
      if (first) {
        first = false;
        if (rec.opcode != static_cast<std::uint8_t>(Opcode::header)) {
          issue(rec.offset, fmt::format("the first record is a {} (0x{:02X}), not a Header",
                                        opcode_name(rec.opcode), rec.opcode));
        }
      }
      if (rec.opcode == static_cast<std::uint8_t>(Opcode::data_end)) {
        data_end(rec);
        return;
      }
      if (rec.opcode == static_cast<std::uint8_t>(Opcode::footer)) {
        issue(rec.offset, "Footer before Data End: the data section has no end marker");
        return;
      }
      top_level(rec);
      r_.good_end = rec.end();
      offset = rec.end();
    }
  }

 private:
  void issue(std::uint64_t offset, std::string message) {
    ++r_.issue_count;
    ReadIssue i{offset, std::move(message)};
    v_.on_issue(i);
    if (r_.issues.size() < options_.max_issues) r_.issues.push_back(std::move(i));
  }
  void skipped(std::uint64_t offset, const std::string& why) {
    ++r_.skipped_records;
    issue(offset, why + " (record skipped)");
  }

  void data_end(const RecordView& rec) {
    r_.data_end = true;
    const auto crc = parse_data_end(rec.body);
    if (!crc) {
      skipped(rec.offset, crc.error);
      return;
    }
    r_.data_section_crc = *crc.value;
    if (options_.verify_crcs && *crc.value != 0) {
      const std::uint32_t actual = crc32(file_.first(static_cast<std::size_t>(rec.offset)));
      if (actual != *crc.value) {
        r_.data_section_crc_ok = false;
        issue(rec.offset,
              fmt::format("data section CRC 0x{:08X} does not match the stored 0x{:08X}", actual,
                          *crc.value));
      }
    }
    r_.complete = has_trailer(file_);
  }

  // Header, Schema, Channel, Message, Metadata, Chunk and its indexes, anything else skipped.
  void top_level(const RecordView& rec) {
    switch (static_cast<Opcode>(rec.opcode)) {
      case Opcode::header: {
        auto h = parse_header(rec.body);
        if (!h) return skipped(rec.offset, h.error);
        if (r_.header) return issue(rec.offset, "a second Header (ignored)");
        r_.header = *h.value;
        v_.on_header(*r_.header);
        return;
      }
      case Opcode::chunk:
        return chunk(rec);
      case Opcode::message_index: {
        std::uint16_t channel = 0;
        auto idx = parse_message_index(rec.body, channel);
        if (!idx) return skipped(rec.offset, idx.error);
        v_.on_message_index(channel, rec.offset, rec.end() - rec.offset);
        return;
      }
      case Opcode::metadata: {
        auto m = parse_metadata(rec.body);
        if (!m) return skipped(rec.offset, m.error);
        v_.on_metadata(*m.value, rec.offset, rec.end() - rec.offset);
        return;
      }
      default:
        if (inner(rec, MessagePosition{false, 0, rec.offset}, rec.offset)) return;
        v_.on_record(rec);
        return;
    }
  }

  // Schema, Channel, Message: legal both at top level and inside chunks. False for others.
  bool inner(const RecordView& rec, const MessagePosition& pos, std::uint64_t file_offset) {
    switch (static_cast<Opcode>(rec.opcode)) {
      case Opcode::schema: {
        auto s = parse_schema(rec.body);
        if (!s) {
          skipped(file_offset, s.error);
          return true;
        }
        auto [it, added] = r_.schemas.emplace(s.value->id, *s.value);
        if (added) {
          v_.on_schema(it->second);
        } else if (!(it->second == *s.value)) {
          issue(file_offset,
                fmt::format("Schema {} redefined differently (first kept)", s.value->id));
        }
        return true;
      }
      case Opcode::channel: {
        auto c = parse_channel(rec.body);
        if (!c) {
          skipped(file_offset, c.error);
          return true;
        }
        if (c.value->schema_id != 0 && r_.schemas.count(c.value->schema_id) == 0) {
          issue(file_offset, fmt::format("Channel {} ({}) names schema {}, not defined before it",
                                         c.value->id, c.value->topic, c.value->schema_id));
        }
        auto [it, added] = r_.channels.emplace(c.value->id, *c.value);
        if (added) {
          v_.on_channel(it->second);
        } else if (!(it->second == *c.value)) {
          issue(file_offset,
                fmt::format("Channel {} redefined differently (first kept)", c.value->id));
        }
        return true;
      }
      case Opcode::message: {
        auto m = parse_message(rec.body);
        if (!m) {
          skipped(file_offset, m.error);
          return true;
        }
        const auto it = r_.channels.find(m.value->channel_id);
        if (it == r_.channels.end()) {
          skipped(file_offset,
                  fmt::format("Message on channel {}, not defined before it", m.value->channel_id));
          return true;
        }
        ++r_.messages;
        v_.on_message(*m.value, it->second, pos);
        return true;
      }
      default:
        return false;
    }
  }

  void chunk(const RecordView& rec) {
    auto c = parse_chunk(rec.body);
    if (!c) return bad_chunk(rec.offset, c.error);
    const ChunkHeader& h = *c.value;
    if (!h.compression.empty()) {
      return bad_chunk(rec.offset, fmt::format("compression \"{}\" is not supported (only "
                                               "uncompressed chunks)",
                                               h.compression));
    }
    if (h.uncompressed_size != h.records.size()) {
      return bad_chunk(rec.offset,
                       fmt::format("uncompressed_size {} differs from the {} bytes stored",
                                   h.uncompressed_size, h.records.size()));
    }
    if (options_.verify_crcs && h.uncompressed_crc != 0) {
      const std::uint32_t actual = crc32(h.records);
      if (actual != h.uncompressed_crc) {
        return bad_chunk(rec.offset, fmt::format("CRC 0x{:08X} does not match the stored 0x{:08X}",
                                                 actual, h.uncompressed_crc));
      }
    }
    // The records' file offset, for issues: the payload is the tail of the body.
    const std::uint64_t records_at = rec.end() - h.records.size();
    std::uint64_t off = 0;
    while (true) {
      const LexResult lex = next_record(h.records, off);
      if (lex.status == LexStatus::end) break;
      if (lex.status != LexStatus::record) {
        issue(records_at + off, "chunk records end inside a record (rest of the chunk skipped)");
        break;
      }
      const RecordView& inner_rec = lex.record;
      if (!inner(inner_rec, MessagePosition{true, rec.offset, inner_rec.offset},
                 records_at + inner_rec.offset)) {
        if (inner_rec.opcode < 0x80) {
          issue(records_at + inner_rec.offset,
                fmt::format("{} inside a chunk (skipped)", opcode_name(inner_rec.opcode)));
        }
      }
      off = inner_rec.end();
    }
    ++r_.chunks;
    v_.on_chunk(ChunkInfo{rec.offset, rec.end() - rec.offset, h});
  }

  void bad_chunk(std::uint64_t offset, const std::string& why) {
    ++r_.bad_chunks;
    issue(offset, fmt::format("Chunk: {} (chunk skipped)", why));
  }

  Bytes file_;
  McapVisitor& v_;
  const ScanOptions& options_;
  ScanResult& r_;
};

template <class T>
tl::expected<T, ReadError> fail(std::string message) {
  return tl::unexpected(ReadError{std::move(message)});
}

}  // namespace

bool has_trailer(Bytes file) {
  if (file.size() < kMagic.size() * 2 + kTrailerSize) return false;
  const Bytes tail = file.last(kTrailerSize);
  if (!std::equal(kMagic.begin(), kMagic.end(), tail.begin() + kFooterRecordSize)) return false;
  if (tail[0] != static_cast<std::uint8_t>(Opcode::footer)) return false;
  std::uint64_t length = 0;
  for (std::size_t i = 0; i < 8; ++i) length |= static_cast<std::uint64_t>(tail[1 + i]) << (8 * i);
  return length == kFooterBodySize;
}

tl::expected<ScanResult, ReadError> scan(Bytes file, McapVisitor& visitor,
                                         const ScanOptions& options) {
  if (!starts_with_magic(file)) {
    return fail<ScanResult>(file.size() < kMagic.size()
                                ? fmt::format("not an MCAP file: only {} bytes", file.size())
                                : "not an MCAP file: no MCAP magic at offset 0");
  }
  ScanResult r;
  r.file_size = file.size();
  r.good_end = kMagic.size();
  Scanner(file, visitor, options, r).run();
  return r;
}

tl::expected<ScanResult, ReadError> scan(Bytes file, const ScanOptions& options) {
  NullVisitor v;
  return scan(file, v, options);
}

tl::expected<Summary, ReadError> read_summary(Bytes file) {
  if (!starts_with_magic(file)) return fail<Summary>("not an MCAP file: no MCAP magic");
  if (!has_trailer(file)) return fail<Summary>("no Footer: the file is unfinished");
  const std::uint64_t footer_at = file.size() - kTrailerSize;
  const auto footer = parse_footer(
      file.subspan(static_cast<std::size_t>(footer_at) + kPrefixSize, kFooterBodySize));
  if (!footer) return fail<Summary>(footer.error);
  Summary s;
  s.footer = *footer.value;
  if (s.footer.summary_start == 0) return s;  // no summary: valid, just not indexed
  if (s.footer.summary_start < kMagic.size() || s.footer.summary_start > footer_at) {
    return fail<Summary>(
        fmt::format("Footer summary_start {} is outside the file", s.footer.summary_start));
  }
  if (s.footer.summary_offset_start != 0 &&
      (s.footer.summary_offset_start < s.footer.summary_start ||
       s.footer.summary_offset_start > footer_at)) {
    return fail<Summary>(fmt::format("Footer summary_offset_start {} is outside the summary",
                                     s.footer.summary_offset_start));
  }
  if (s.footer.summary_crc != 0) {
    const auto start = static_cast<std::size_t>(s.footer.summary_start);
    const std::size_t n = static_cast<std::size_t>(footer_at) - start + kFooterRecordSize - 4;
    s.crc_ok = crc32(file.subspan(start, n)) == s.footer.summary_crc;
  }
  const Bytes summary = file.subspan(0, static_cast<std::size_t>(footer_at));
  std::uint64_t off = s.footer.summary_start;
  while (off < footer_at) {
    const LexResult lex = next_record(summary, off);
    if (lex.status != LexStatus::record) {
      return fail<Summary>(fmt::format("summary record at {} runs past the Footer", off));
    }
    const RecordView& rec = lex.record;
    std::string error;
    switch (static_cast<Opcode>(rec.opcode)) {
      case Opcode::schema: {
        auto v = parse_schema(rec.body);
        if (v) s.schemas.push_back(std::move(*v.value));
        error = v.error;
        break;
      }
      case Opcode::channel: {
        auto v = parse_channel(rec.body);
        if (v) s.channels.push_back(std::move(*v.value));
        error = v.error;
        break;
      }
      case Opcode::statistics: {
        auto v = parse_statistics(rec.body);
        if (v && s.statistics) error = "a second Statistics record";
        if (v) s.statistics = std::move(*v.value);
        if (!v) error = v.error;
        break;
      }
      case Opcode::chunk_index: {
        auto v = parse_chunk_index(rec.body);
        if (v) {
          if (v.value->chunk_start_offset + v.value->chunk_length > s.footer.summary_start) {
            error = fmt::format("Chunk Index points at {}+{}, past the data section",
                                v.value->chunk_start_offset, v.value->chunk_length);
          }
          s.chunk_indexes.push_back(std::move(*v.value));
        }
        if (!v) error = v.error;
        break;
      }
      case Opcode::metadata_index: {
        auto v = parse_metadata_index(rec.body);
        if (v) s.metadata_indexes.push_back(std::move(*v.value));
        error = v.error;
        break;
      }
      case Opcode::summary_offset: {
        auto v = parse_summary_offset(rec.body);
        if (v) s.summary_offsets.push_back(*v.value);
        error = v.error;
        break;
      }
      default:
        break;  // Attachment Indexes, private records: not ours to read
    }
    if (!error.empty()) return fail<Summary>(fmt::format("summary at {}: {}", rec.offset, error));
    off = rec.end();
  }
  return s;
}

}  // namespace cavemap::protocol::mcap
