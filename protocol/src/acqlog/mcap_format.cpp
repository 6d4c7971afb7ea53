#include "cavemap/protocol/acqlog/mcap_format.hpp"

#include <zlib.h>

#include <algorithm>
#include <limits>

#include <fmt/format.h>

namespace cavemap::protocol::mcap {
namespace {

void put_le(ByteVector& out, std::uint64_t v, int bytes) {
  for (int i = 0; i < bytes; ++i) out.push_back(static_cast<std::uint8_t>((v >> (8 * i)) & 0xFF));
}

// Bounds-checked reading of one record body. The first failed read records why and every
// later read returns zero, so a parser reads its fields straight through and checks once.
class Cursor {
 public:
  Cursor(Bytes body, const char* record) : body_(body), record_(record) {}

  std::uint8_t u8(const char* field) { return static_cast<std::uint8_t>(fixed(field, 1)); }
  std::uint16_t u16(const char* field) { return static_cast<std::uint16_t>(fixed(field, 2)); }
  std::uint32_t u32(const char* field) { return static_cast<std::uint32_t>(fixed(field, 4)); }
  std::uint64_t u64(const char* field) { return fixed(field, 8); }

  Bytes take(const char* field, std::uint64_t n) {
    if (failed() || n > remaining()) {
      fail(fmt::format("{} length {} runs past the {}-byte record", field, n, body_.size()));
      return {};
    }
    Bytes b = body_.subspan(pos_, static_cast<std::size_t>(n));
    pos_ += static_cast<std::size_t>(n);
    return b;
  }
  std::string string(const char* field) {
    const std::uint32_t n = u32(field);
    const Bytes b = take(field, n);
    return std::string(as_chars(b));
  }
  Bytes bytes_u32(const char* field) { return take(field, u32(field)); }
  Bytes bytes_u64(const char* field) { return take(field, u64(field)); }
  Bytes rest() {
    if (failed()) return {};
    Bytes b = body_.subspan(pos_);
    pos_ = body_.size();
    return b;
  }
  // A Map or Array: its u32 byte length, then a sub-cursor over exactly those bytes.
  Cursor sub(const char* field) { return Cursor(take(field, u32(field)), record_, failed()); }

  [[nodiscard]] bool failed() const { return !error_.empty(); }
  [[nodiscard]] bool at_end() const { return pos_ >= body_.size(); }
  [[nodiscard]] std::size_t remaining() const { return body_.size() - pos_; }
  [[nodiscard]] const std::string& error() const { return error_; }
  void fail(const std::string& why) {
    if (error_.empty()) error_ = fmt::format("{}: {}", record_, why);
  }
  // Takes over a sub-cursor's failure (already prefixed with the record name).
  void adopt(const Cursor& sub) {
    if (sub.failed() && error_.empty()) error_ = sub.error_;
  }

 private:
  Cursor(Bytes body, const char* record, bool failed) : body_(body), record_(record) {
    if (failed) error_ = "-";
  }
  std::uint64_t fixed(const char* field, std::size_t n) {
    if (failed()) return 0;
    if (n > remaining()) {
      fail(fmt::format("{} needs {} bytes at offset {} of the {}-byte record", field, n, pos_,
                       body_.size()));
      return 0;
    }
    std::uint64_t v = 0;
    for (std::size_t i = 0; i < n; ++i) v |= static_cast<std::uint64_t>(body_[pos_ + i]) << (8 * i);
    pos_ += n;
    return v;
  }

  Bytes body_;
  const char* record_;
  std::size_t pos_ = 0;
  std::string error_;
};

template <class T>
Parsed<T> done(Cursor& c, T value) {
  Parsed<T> p;
  if (c.failed()) {
    p.error = c.error();
  } else {
    p.value = std::move(value);
  }
  return p;
}

void join(Cursor& parent, const Cursor& sub) {
  parent.adopt(sub);
}

StringMap read_string_map(Cursor& c, const char* field) {
  Cursor m = c.sub(field);
  StringMap out;
  while (!m.failed() && !m.at_end()) {
    std::string k = m.string("metadata key");
    std::string v = m.string("metadata value");
    if (m.failed()) break;
    if (!out.emplace(std::move(k), std::move(v)).second) m.fail("duplicate metadata key");
  }
  join(c, m);
  return out;
}

std::map<std::uint16_t, std::uint64_t> read_u16_u64_map(Cursor& c, const char* field) {
  Cursor m = c.sub(field);
  std::map<std::uint16_t, std::uint64_t> out;
  while (!m.failed() && !m.at_end()) {
    const std::uint16_t k = m.u16(field);
    const std::uint64_t v = m.u64(field);
    if (m.failed()) break;
    if (!out.emplace(k, v).second) m.fail(fmt::format("{}: duplicate key {}", field, k));
  }
  join(c, m);
  return out;
}

}  // namespace

std::string_view opcode_name(std::uint8_t opcode) {
  switch (static_cast<Opcode>(opcode)) {
    case Opcode::header:
      return "Header";
    case Opcode::footer:
      return "Footer";
    case Opcode::schema:
      return "Schema";
    case Opcode::channel:
      return "Channel";
    case Opcode::message:
      return "Message";
    case Opcode::chunk:
      return "Chunk";
    case Opcode::message_index:
      return "Message Index";
    case Opcode::chunk_index:
      return "Chunk Index";
    case Opcode::attachment:
      return "Attachment";
    case Opcode::attachment_index:
      return "Attachment Index";
    case Opcode::statistics:
      return "Statistics";
    case Opcode::metadata:
      return "Metadata";
    case Opcode::metadata_index:
      return "Metadata Index";
    case Opcode::summary_offset:
      return "Summary Offset";
    case Opcode::data_end:
      return "Data End";
  }
  return opcode >= 0x80 ? "private record" : "unknown record";
}

std::uint32_t crc32(Bytes bytes, std::uint32_t running) {
  uLong crc = running;
  const std::uint8_t* p = bytes.data();
  std::size_t n = bytes.size();
  constexpr std::size_t kStep = std::numeric_limits<uInt>::max() / 2 + 1;  // zlib takes uInt
  while (n > 0) {
    const std::size_t step = std::min(n, kStep);
    crc = ::crc32(crc, p, static_cast<uInt>(step));
    p += step;
    n -= step;
  }
  return static_cast<std::uint32_t>(crc);
}

// ---- RecordBuilder --------------------------------------------------------------------------

void RecordBuilder::begin(Opcode opcode) {
  record_start_ = out_.size();
  open_ = true;
  out_.push_back(static_cast<std::uint8_t>(opcode));
  put_le(out_, 0, 8);  // patched by finish()
}

void RecordBuilder::finish() {
  if (!open_) return;
  open_ = false;
  const std::uint64_t length = out_.size() - record_start_ - kPrefixSize;
  for (int i = 0; i < 8; ++i) {
    out_[record_start_ + 1 + static_cast<std::size_t>(i)] =
        static_cast<std::uint8_t>((length >> (8 * i)) & 0xFF);
  }
}

void RecordBuilder::u16(std::uint16_t v) {
  put_le(out_, v, 2);
}
void RecordBuilder::u32(std::uint32_t v) {
  put_le(out_, v, 4);
}
void RecordBuilder::u64(std::uint64_t v) {
  put_le(out_, v, 8);
}
void RecordBuilder::string(std::string_view s) {
  bytes_u32(as_bytes(s));
}
void RecordBuilder::bytes_u32(Bytes b) {
  u32(static_cast<std::uint32_t>(b.size()));
  raw(b);
}
void RecordBuilder::bytes_u64(Bytes b) {
  u64(b.size());
  raw(b);
}
void RecordBuilder::raw(Bytes b) {
  out_.insert(out_.end(), b.begin(), b.end());
}
void RecordBuilder::string_map(const StringMap& m) {
  std::uint64_t n = 0;
  for (const auto& [k, v] : m) n += 8 + k.size() + v.size();
  u32(static_cast<std::uint32_t>(n));
  for (const auto& [k, v] : m) {
    string(k);
    string(v);
  }
}
void RecordBuilder::u16_u64_map(const std::map<std::uint16_t, std::uint64_t>& m) {
  u32(static_cast<std::uint32_t>(10 * m.size()));
  for (const auto& [k, v] : m) {
    u16(k);
    u64(v);
  }
}

void encode(RecordBuilder& b, const Header& r) {
  b.begin(Opcode::header);
  b.string(r.profile);
  b.string(r.library);
  b.finish();
}

void encode(RecordBuilder& b, const Schema& r) {
  b.begin(Opcode::schema);
  b.u16(r.id);
  b.string(r.name);
  b.string(r.encoding);
  b.bytes_u32(r.data);
  b.finish();
}

void encode(RecordBuilder& b, const Channel& r) {
  b.begin(Opcode::channel);
  b.u16(r.id);
  b.u16(r.schema_id);
  b.string(r.topic);
  b.string(r.message_encoding);
  b.string_map(r.metadata);
  b.finish();
}

void encode(RecordBuilder& b, const ChunkIndex& r) {
  b.begin(Opcode::chunk_index);
  b.u64(r.message_start_time);
  b.u64(r.message_end_time);
  b.u64(r.chunk_start_offset);
  b.u64(r.chunk_length);
  b.u16_u64_map(r.message_index_offsets);
  b.u64(r.message_index_length);
  b.string(r.compression);
  b.u64(r.compressed_size);
  b.u64(r.uncompressed_size);
  b.finish();
}

void encode(RecordBuilder& b, const Statistics& r) {
  b.begin(Opcode::statistics);
  b.u64(r.message_count);
  b.u16(r.schema_count);
  b.u32(r.channel_count);
  b.u32(r.attachment_count);
  b.u32(r.metadata_count);
  b.u32(r.chunk_count);
  b.u64(r.message_start_time);
  b.u64(r.message_end_time);
  b.u16_u64_map(r.channel_message_counts);
  b.finish();
}

void encode(RecordBuilder& b, const Metadata& r) {
  b.begin(Opcode::metadata);
  b.string(r.name);
  b.string_map(r.metadata);
  b.finish();
}

void encode(RecordBuilder& b, const MetadataIndex& r) {
  b.begin(Opcode::metadata_index);
  b.u64(r.offset);
  b.u64(r.length);
  b.string(r.name);
  b.finish();
}

void encode(RecordBuilder& b, const SummaryOffset& r) {
  b.begin(Opcode::summary_offset);
  b.u8(r.group_opcode);
  b.u64(r.group_start);
  b.u64(r.group_length);
  b.finish();
}

void encode_message(RecordBuilder& b, const MessageView& m) {
  b.begin(Opcode::message);
  b.u16(m.channel_id);
  b.u32(m.sequence);
  b.u64(m.log_time);
  b.u64(m.publish_time);
  b.raw(m.data);
  b.finish();
}

// ---- Lexing and parsing ---------------------------------------------------------------------

LexResult next_record(Bytes range, std::uint64_t offset) {
  LexResult r;
  if (offset >= range.size()) {
    r.status = offset == range.size() ? LexStatus::end : LexStatus::truncated;
    return r;
  }
  const std::uint64_t left = range.size() - offset;
  if (range[static_cast<std::size_t>(offset)] == 0x00) {
    r.status = LexStatus::zero_fill;
    return r;
  }
  if (left < kPrefixSize) {
    r.status = LexStatus::truncated;
    return r;
  }
  std::uint64_t length = 0;
  for (std::size_t i = 0; i < 8; ++i) {
    length |= static_cast<std::uint64_t>(range[static_cast<std::size_t>(offset) + 1 + i])
              << (8 * i);
  }
  if (length > left - kPrefixSize) {
    r.status = LexStatus::truncated;
    return r;
  }
  r.status = LexStatus::record;
  r.record.opcode = range[static_cast<std::size_t>(offset)];
  r.record.offset = offset;
  r.record.body = range.subspan(static_cast<std::size_t>(offset) + kPrefixSize,
                                static_cast<std::size_t>(length));
  return r;
}

Parsed<Header> parse_header(Bytes body) {
  Cursor c(body, "Header");
  Header h;
  h.profile = c.string("profile");
  h.library = c.string("library");
  return done(c, std::move(h));
}

Parsed<Schema> parse_schema(Bytes body) {
  Cursor c(body, "Schema");
  Schema s;
  s.id = c.u16("id");
  s.name = c.string("name");
  s.encoding = c.string("encoding");
  const Bytes data = c.bytes_u32("data");
  s.data.assign(data.begin(), data.end());
  if (!c.failed() && s.id == 0) c.fail("id 0 is reserved");
  return done(c, std::move(s));
}

Parsed<Channel> parse_channel(Bytes body) {
  Cursor c(body, "Channel");
  Channel ch;
  ch.id = c.u16("id");
  ch.schema_id = c.u16("schema_id");
  ch.topic = c.string("topic");
  ch.message_encoding = c.string("message_encoding");
  ch.metadata = read_string_map(c, "metadata");
  if (!c.failed() && ch.message_encoding.empty()) c.fail("message_encoding is empty");
  return done(c, std::move(ch));
}

Parsed<MessageView> parse_message(Bytes body) {
  Cursor c(body, "Message");
  MessageView m;
  m.channel_id = c.u16("channel_id");
  m.sequence = c.u32("sequence");
  m.log_time = c.u64("log_time");
  m.publish_time = c.u64("publish_time");
  m.data = c.rest();
  return done(c, m);
}

Parsed<ChunkHeader> parse_chunk(Bytes body) {
  Cursor c(body, "Chunk");
  ChunkHeader h;
  h.message_start_time = c.u64("message_start_time");
  h.message_end_time = c.u64("message_end_time");
  h.uncompressed_size = c.u64("uncompressed_size");
  h.uncompressed_crc = c.u32("uncompressed_crc");
  h.compression = c.string("compression");
  h.records = c.bytes_u64("records");
  return done(c, std::move(h));
}

Parsed<std::vector<MessageIndexEntry>> parse_message_index(Bytes body, std::uint16_t& channel) {
  Cursor c(body, "Message Index");
  channel = c.u16("channel_id");
  Cursor a = c.sub("records");
  std::vector<MessageIndexEntry> entries;
  if (!a.failed() && a.remaining() % 16 != 0) {
    a.fail(fmt::format("records byte length {} is not a multiple of 16", a.remaining()));
  }
  if (!a.failed()) entries.reserve(a.remaining() / 16);  // bounded by the record itself
  while (!a.failed() && !a.at_end()) {
    MessageIndexEntry e;
    e.log_time = a.u64("log_time");
    e.offset = a.u64("offset");
    entries.push_back(e);
  }
  join(c, a);
  return done(c, std::move(entries));
}

Parsed<ChunkIndex> parse_chunk_index(Bytes body) {
  Cursor c(body, "Chunk Index");
  ChunkIndex i;
  i.message_start_time = c.u64("message_start_time");
  i.message_end_time = c.u64("message_end_time");
  i.chunk_start_offset = c.u64("chunk_start_offset");
  i.chunk_length = c.u64("chunk_length");
  i.message_index_offsets = read_u16_u64_map(c, "message_index_offsets");
  i.message_index_length = c.u64("message_index_length");
  i.compression = c.string("compression");
  i.compressed_size = c.u64("compressed_size");
  i.uncompressed_size = c.u64("uncompressed_size");
  return done(c, std::move(i));
}

Parsed<Statistics> parse_statistics(Bytes body) {
  Cursor c(body, "Statistics");
  Statistics s;
  s.message_count = c.u64("message_count");
  s.schema_count = c.u16("schema_count");
  s.channel_count = c.u32("channel_count");
  s.attachment_count = c.u32("attachment_count");
  s.metadata_count = c.u32("metadata_count");
  s.chunk_count = c.u32("chunk_count");
  s.message_start_time = c.u64("message_start_time");
  s.message_end_time = c.u64("message_end_time");
  s.channel_message_counts = read_u16_u64_map(c, "channel_message_counts");
  return done(c, std::move(s));
}

Parsed<Metadata> parse_metadata(Bytes body) {
  Cursor c(body, "Metadata");
  Metadata m;
  m.name = c.string("name");
  m.metadata = read_string_map(c, "metadata");
  return done(c, std::move(m));
}

Parsed<MetadataIndex> parse_metadata_index(Bytes body) {
  Cursor c(body, "Metadata Index");
  MetadataIndex m;
  m.offset = c.u64("offset");
  m.length = c.u64("length");
  m.name = c.string("name");
  return done(c, std::move(m));
}

Parsed<SummaryOffset> parse_summary_offset(Bytes body) {
  Cursor c(body, "Summary Offset");
  SummaryOffset s;
  s.group_opcode = c.u8("group_opcode");
  s.group_start = c.u64("group_start");
  s.group_length = c.u64("group_length");
  return done(c, s);
}

Parsed<Footer> parse_footer(Bytes body) {
  Cursor c(body, "Footer");
  Footer f;
  f.summary_start = c.u64("summary_start");
  f.summary_offset_start = c.u64("summary_offset_start");
  f.summary_crc = c.u32("summary_crc");
  return done(c, f);
}

Parsed<std::uint32_t> parse_data_end(Bytes body) {
  Cursor c(body, "Data End");
  const std::uint32_t crc = c.u32("data_section_crc");
  return done(c, crc);
}

}  // namespace cavemap::protocol::mcap
