#include "cavemap/protocol/acqlog/mcap_reader.hpp"

#include <algorithm>
#include <cstring>

#include <fmt/format.h>

namespace cavemap::protocol::mcap {
namespace {

bool starts_with_magic(Bytes file) {
  return file.size() >= kMagic.size() && std::equal(kMagic.begin(), kMagic.end(), file.begin());
}

class NullVisitor final : public McapVisitor {};

// How far back from a resynchronisation target the scanner looks for the records just before
// it (Channels, Message Indexes), and how many it follows: a daemon file has a few dozen
// between two chunks.
constexpr std::uint64_t kChainWindow = 64 * 1024;
constexpr int kChainRecords = 256;

// Top-level records that may sit between two chunks, parsed to prove a chain back from a
// resynchronisation target is made of records, not of bytes that happen to look like one.
// Not Messages: a damaged chunk's own records chain as well as any, and a message outside a
// chunk would be invisible to an indexed reader of the recovered file. (A chunked file, as
// cavemap writes, has none; an unchunked file damaged in the middle is read up to the damage.)
bool plausible_between_chunks(const RecordView& rec) {
  switch (static_cast<Opcode>(rec.opcode)) {
    case Opcode::schema:
      return static_cast<bool>(parse_schema(rec.body));
    case Opcode::channel:
      return static_cast<bool>(parse_channel(rec.body));
    case Opcode::message_index: {
      std::uint16_t channel = 0;
      return static_cast<bool>(parse_message_index(rec.body, channel));
    }
    case Opcode::metadata:
      return static_cast<bool>(parse_metadata(rec.body));
    default:
      return false;
  }
}

class Scanner {
 public:
  // What became of a top-level record: kept, read but not kept (skipped, ignored, damaged), or
  // so damaged that its length cannot be followed.
  enum class Kept { yes, no, resync };

  Scanner(Bytes file, McapVisitor& visitor, const ScanOptions& options, ScanResult& result)
      : file_(file), v_(visitor), options_(options), r_(result) {
    // Chunks are CRC-checked once more at most per byte of the file when resynchronising.
    crc_budget_ = 4 * static_cast<std::uint64_t>(file.size()) + (1 << 20);
    if (has_trailer(file_)) {
      if (auto s = read_summary(file_)) {
        for (Schema& sc : s->schemas) summary_schemas_.emplace(sc.id, std::move(sc));
        for (Channel& c : s->channels) summary_channels_.emplace(c.id, std::move(c));
        if (s->statistics) {
          r_.summary_messages = s->statistics->message_count;
          r_.summary_channel_messages = s->statistics->channel_message_counts;
        }
        if (s->footer.summary_start >= kMagic.size() + kDataEndRecordSize) {
          data_end_at_ = s->footer.summary_start - kDataEndRecordSize;
        }
      }
    }
  }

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
        const bool zeros = lex.status == LexStatus::zero_fill;
        if (const auto next = resync(offset)) {
          damage(offset, *next - offset,
                 zeros ? "zero bytes where a record should start"
                       : "a record whose length runs past the end of the file");
          offset = *next;
          continue;
        }
        r_.truncated = true;
        if (zeros) {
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
      // After damage and until the next good chunk, bytes that lex as some record but are
      // not one that belongs between chunks are more damage; so is an end marker anywhere but
      // where the Footer says the data section ends.
      const bool end_marker = rec.opcode == static_cast<std::uint8_t>(Opcode::data_end) ||
                              rec.opcode == static_cast<std::uint8_t>(Opcode::footer);
      const bool stray =
          suspect_ && (end_marker ? data_end_at_ != rec.offset
                                  : rec.opcode != static_cast<std::uint8_t>(Opcode::chunk) &&
                                        !plausible_between_chunks(rec));
      if (!stray && rec.opcode == static_cast<std::uint8_t>(Opcode::data_end)) {
        data_end(rec);
        return;
      }
      if (!stray && rec.opcode == static_cast<std::uint8_t>(Opcode::footer)) {
        issue(rec.offset, "Footer before Data End: the data section has no end marker");
        return;
      }
      const Kept kept = stray ? Kept::resync : top_level(rec);
      if (kept == Kept::resync) {
        const auto next = resync(offset);
        if (!next) {
          r_.truncated = true;
          return;
        }
        damage(offset, *next - offset,
               stray ? "bytes that are not a record" : "a chunk whose length cannot be trusted");
        offset = *next;
        continue;
      }
      if (kept == Kept::yes) v_.on_top_level(rec);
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
  // A top-level Schema or Channel that does not parse: damage (what it defined may be needed
  // later, and the summary may have it), left out of a recovered file.
  void damaged_definition(const RecordView& rec, std::uint64_t file_offset,
                          const std::string& why) {
    if (rec.offset != file_offset) return skipped(file_offset, why);  // inside a good chunk
    dropped_ = true;
    damage(file_offset, rec.end() - rec.offset, why, /*chain_broken=*/false);
  }
  // `chain_broken`: the bytes were not records at all (zeros, garbage, a bad chunk): until the
  // next good chunk, what looks like a record is suspect.
  void damage(std::uint64_t offset, std::uint64_t length, std::string why,
              bool chain_broken = true) {
    damaged_seen_ = true;
    if (chain_broken) {
      suspect_ = true;
      orphans_ = true;  // Message Indexes right after belonged to what was lost
    }
    DamagedRegion d{offset, length, std::move(why)};
    ++r_.damaged_count;
    r_.damaged_bytes += length;
    issue(offset,
          fmt::format("{} bytes unreadable from offset {} ({}); skipped", length, offset, d.why));
    v_.on_damage(d);
    if (r_.damaged.size() < options_.max_damaged) r_.damaged.push_back(std::move(d));
  }
  // Message Indexes that follow a damaged chunk index nothing the file still holds: they join
  // its damaged region.
  void orphan(const RecordView& rec) {
    const std::uint64_t length = rec.end() - rec.offset;
    ++r_.damaged_count;
    r_.damaged_bytes += length;
    DamagedRegion d{rec.offset, length, "a Message Index of a damaged chunk"};
    v_.on_damage(d);
    if (!r_.damaged.empty() && r_.damaged.back().offset + r_.damaged.back().length == rec.offset) {
      r_.damaged.back().length += length;
      --r_.damaged_count;
    } else if (r_.damaged.size() < options_.max_damaged) {
      r_.damaged.push_back(std::move(d));
    }
  }

  // A Chunk record at `at` that is whole, uncompressed, of the size it says and with a CRC
  // that matches: no run of damaged bytes passes for one.
  bool verified_chunk(std::uint64_t at) {
    const LexResult lex = next_record(file_, at);
    if (lex.status != LexStatus::record ||
        lex.record.opcode != static_cast<std::uint8_t>(Opcode::chunk)) {
      return false;
    }
    const auto c = parse_chunk(lex.record.body);
    if (!c || !c.value->compression.empty() || c.value->uncompressed_crc == 0 ||
        c.value->uncompressed_size != c.value->records.size()) {
      return false;
    }
    if (crc_budget_ < c.value->records.size()) return false;
    crc_budget_ -= c.value->records.size();
    return crc32(c.value->records) == c.value->uncompressed_crc;
  }

  // Whether whole, plausible records lead from `p` exactly to `target`.
  [[nodiscard]] bool chains_to(std::uint64_t p, std::uint64_t target) const {
    const Bytes before = file_.first(static_cast<std::size_t>(target));
    for (int n = 0; n < kChainRecords && p < target; ++n) {
      const LexResult lex = next_record(before, p);
      if (lex.status != LexStatus::record || !plausible_between_chunks(lex.record)) return false;
      p = lex.record.end();
    }
    return p == target;
  }

  // Where reading can go on after the record chain broke at `from`: the earliest offset from
  // which whole records lead to the next verified chunk (or to the Data End the Footer names).
  std::optional<std::uint64_t> resync(std::uint64_t from) {
    std::optional<std::uint64_t> target;
    const std::uint8_t chunk_op = static_cast<std::uint8_t>(Opcode::chunk);
    const std::uint64_t limit =
        std::min<std::uint64_t>(file_.size(), data_end_at_ ? *data_end_at_ : file_.size());
    for (std::uint64_t at = from + 1; at < limit && crc_budget_ > 0;) {
      const auto* begin = file_.data() + at;
      const auto* hit = static_cast<const std::uint8_t*>(
          std::memchr(begin, chunk_op, static_cast<std::size_t>(limit - at)));
      if (hit == nullptr) break;
      at += static_cast<std::uint64_t>(hit - begin);
      if (verified_chunk(at)) {
        target = at;
        break;
      }
      ++at;
    }
    if (!target && data_end_at_ && *data_end_at_ > from) {
      const LexResult lex = next_record(file_, *data_end_at_);
      if (lex.status == LexStatus::record &&
          lex.record.opcode == static_cast<std::uint8_t>(Opcode::data_end)) {
        target = data_end_at_;
      }
    }
    if (!target) return std::nullopt;
    const std::uint64_t window_start = *target - std::min(*target - from, kChainWindow);
    for (std::uint64_t p = std::max(window_start, from + 1); p < *target; ++p) {
      if (!chains_to(p, *target)) continue;
      // Message Indexes at the head of the chain index the chunk the damage took: skip them.
      while (p < *target) {
        const LexResult lex = next_record(file_, p);
        if (lex.record.opcode != static_cast<std::uint8_t>(Opcode::message_index)) break;
        p = lex.record.end();
      }
      return p;
    }
    return target;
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
  Kept top_level(const RecordView& rec) {
    if (rec.opcode != static_cast<std::uint8_t>(Opcode::message_index)) orphans_ = false;
    const auto kept = [](bool yes) { return yes ? Kept::yes : Kept::no; };
    switch (static_cast<Opcode>(rec.opcode)) {
      case Opcode::header: {
        auto h = parse_header(rec.body);
        if (!h) {
          skipped(rec.offset, h.error);
          return Kept::no;
        }
        if (r_.header) {
          issue(rec.offset, "a second Header (ignored)");
          return Kept::no;
        }
        r_.header = *h.value;
        v_.on_header(*r_.header);
        return Kept::yes;
      }
      case Opcode::chunk:
        return chunk(rec);
      case Opcode::message_index: {
        if (orphans_) {
          orphan(rec);
          return Kept::no;
        }
        std::uint16_t channel = 0;
        auto idx = parse_message_index(rec.body, channel);
        if (!idx) {
          skipped(rec.offset, idx.error);
          return Kept::no;
        }
        v_.on_message_index(channel, rec.offset, rec.end() - rec.offset);
        return Kept::yes;
      }
      case Opcode::metadata: {
        auto m = parse_metadata(rec.body);
        if (!m) {
          skipped(rec.offset, m.error);
          return Kept::no;
        }
        v_.on_metadata(*m.value, rec.offset, rec.end() - rec.offset);
        return Kept::yes;
      }
      default: {
        const std::uint64_t skipped_before = r_.skipped_records;
        replaced_ = false;
        dropped_ = false;
        if (inner(rec, MessagePosition{false, 0, rec.offset}, rec.offset)) {
          // A definition the summary corrected was handed on as restored: not this one.
          return kept(r_.skipped_records == skipped_before && !replaced_ && !dropped_);
        }
        v_.on_record(rec);
        return Kept::yes;
      }
    }
  }

  // After damage, the Schema a Channel names, from the summary.
  bool restore_schema(std::uint16_t id) {
    if (!damaged_seen_) return false;
    const auto sc = summary_schemas_.find(id);
    if (sc == summary_schemas_.end()) return false;
    const auto [it, added] = r_.schemas.emplace(sc->first, sc->second);
    v_.on_restored_schema(it->second);
    v_.on_schema(it->second);
    return true;
  }

  // After damage, the Channel (and Schema) a message needs, from the summary.
  const Channel* restore_channel(std::uint16_t id) {
    if (!damaged_seen_) return nullptr;
    const auto c = summary_channels_.find(id);
    if (c == summary_channels_.end()) return nullptr;
    if (c->second.schema_id != 0 && r_.schemas.count(c->second.schema_id) == 0 &&
        !restore_schema(c->second.schema_id)) {
      return nullptr;
    }
    const auto [it, added] = r_.channels.emplace(id, c->second);
    ++r_.restored_channels;
    v_.on_restored_channel(it->second);
    v_.on_channel(it->second);
    return &it->second;
  }

  // Schema, Channel, Message: legal both at top level and inside chunks. False for others.
  bool inner(const RecordView& rec, const MessagePosition& pos, std::uint64_t file_offset) {
    switch (static_cast<Opcode>(rec.opcode)) {
      case Opcode::schema: {
        auto s = parse_schema(rec.body);
        if (!s) {
          damaged_definition(rec, file_offset, s.error);
          return true;
        }
        if (const auto copy = summary_schemas_.find(s.value->id);
            copy != summary_schemas_.end() && !(copy->second == *s.value) &&
            r_.schemas.count(s.value->id) == 0) {
          issue(file_offset, fmt::format("Schema {} differs from the summary's copy: damaged; "
                                         "the summary's is used",
                                         s.value->id));
          damaged_seen_ = true;
          replaced_ = true;
          s.value = copy->second;
          v_.on_restored_schema(copy->second);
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
          damaged_definition(rec, file_offset, c.error);
          return true;
        }
        if (const auto copy = summary_channels_.find(c.value->id);
            copy != summary_channels_.end() && !(copy->second == *c.value) &&
            r_.channels.count(c.value->id) == 0) {
          issue(file_offset, fmt::format("Channel {} differs from the summary's copy: damaged; "
                                         "the summary's ({}) is used",
                                         c.value->id, copy->second.topic));
          damaged_seen_ = true;
          replaced_ = true;
          c.value = copy->second;
          v_.on_restored_channel(copy->second);
        }
        if (c.value->schema_id != 0 && r_.schemas.count(c.value->schema_id) == 0 &&
            !restore_schema(c.value->schema_id)) {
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
        const Channel* channel =
            it != r_.channels.end() ? &it->second : restore_channel(m.value->channel_id);
        if (channel == nullptr) {
          skipped(file_offset,
                  fmt::format("Message on channel {}, not defined before it", m.value->channel_id));
          return true;
        }
        ++r_.messages;
        v_.on_message(*m.value, *channel, pos);
        return true;
      }
      default:
        return false;
    }
  }

  Kept chunk(const RecordView& rec) {
    auto c = parse_chunk(rec.body);
    if (!c) return bad_chunk(rec, c.error);
    const ChunkHeader& h = *c.value;
    if (!h.compression.empty()) {
      // Not damage: another writer's chunk this reader cannot open. It is kept as it is.
      ++r_.bad_chunks;
      issue(rec.offset, fmt::format("Chunk: compression \"{}\" is not supported (only "
                                    "uncompressed chunks; chunk skipped)",
                                    h.compression));
      return Kept::yes;
    }
    if (h.uncompressed_size != h.records.size()) {
      return bad_chunk(rec, fmt::format("uncompressed_size {} differs from the {} bytes stored",
                                        h.uncompressed_size, h.records.size()));
    }
    if (options_.verify_crcs && h.uncompressed_crc != 0) {
      const std::uint32_t actual = crc32(h.records);
      if (actual != h.uncompressed_crc) {
        return bad_chunk(rec, fmt::format("CRC 0x{:08X} does not match the stored 0x{:08X}", actual,
                                          h.uncompressed_crc));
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
    suspect_ = false;
    v_.on_chunk(ChunkInfo{rec.offset, rec.end() - rec.offset, h});
    return Kept::yes;
  }

  // A bad chunk is skipped by its length when what follows it is a record that belongs there
  // (a bit flipped in its payload); otherwise its length is damaged too.
  Kept bad_chunk(const RecordView& rec, const std::string& why) {
    ++r_.bad_chunks;
    const LexResult after = next_record(file_, rec.end());
    const bool length_ok = after.status == LexStatus::end ||
                           (after.status == LexStatus::record &&
                            (after.record.opcode == static_cast<std::uint8_t>(Opcode::chunk) ||
                             after.record.opcode == static_cast<std::uint8_t>(Opcode::data_end) ||
                             plausible_between_chunks(after.record)));
    if (!length_ok) {
      issue(rec.offset, fmt::format("Chunk: {} (chunk skipped)", why));
      return Kept::resync;
    }
    damage(rec.offset, rec.end() - rec.offset, fmt::format("Chunk: {}", why));
    return Kept::no;
  }

  Bytes file_;
  McapVisitor& v_;
  const ScanOptions& options_;
  ScanResult& r_;
  std::uint64_t crc_budget_ = 0;
  bool damaged_seen_ = false;
  bool suspect_ = false;   // since the last damage, no chunk verified yet
  bool replaced_ = false;  // the record just read was replaced by the summary's copy
  bool dropped_ = false;   // the record just read was damaged
  bool orphans_ = false;
  std::optional<std::uint64_t> data_end_at_;
  std::map<std::uint16_t, Schema> summary_schemas_;
  std::map<std::uint16_t, Channel> summary_channels_;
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
