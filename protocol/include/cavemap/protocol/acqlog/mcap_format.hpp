#pragma once
// MCAP version 0, the container of the acquisition log: opcodes, record types, and the byte
// level encoding shared by the writer, the reader and the recovery (docs/protocols/mcap.md).
//
// Everything is little-endian and unaligned; records are `opcode:u8 length:u64 body`, and a
// reader moves on by `9 + length`, never by adding up field sizes (docs/protocols/mcap.md,
// "Records", the extension rule). Nothing here allocates from a length field: parsing works on
// views of the input.

#include <array>
#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "cavemap/protocol/common/bytes.hpp"

namespace cavemap::protocol::mcap {

// "\x89MCAP0\r\n": the first and last 8 bytes of every complete file (docs/protocols/mcap.md,
// "Basics").
inline constexpr std::array<std::uint8_t, 8> kMagic = {0x89, 'M', 'C', 'A', 'P', '0', '\r', '\n'};
inline constexpr std::size_t kPrefixSize = 9;  // opcode u8 + length u64
inline constexpr std::size_t kFooterBodySize = 20;
inline constexpr std::size_t kFooterRecordSize = kPrefixSize + kFooterBodySize;  // 29
// Footer record and trailing magic: the last 37 bytes of every complete file
// (docs/protocols/mcap.md, "Record layouts").
inline constexpr std::size_t kTrailerSize = kFooterRecordSize + kMagic.size();
inline constexpr std::size_t kMessageHeaderSize = 22;  // channel, sequence, log, publish time
inline constexpr std::size_t kDataEndRecordSize = kPrefixSize + 4;

enum class Opcode : std::uint8_t {
  header = 0x01,
  footer = 0x02,
  schema = 0x03,
  channel = 0x04,
  message = 0x05,
  chunk = 0x06,
  message_index = 0x07,
  chunk_index = 0x08,
  attachment = 0x09,
  attachment_index = 0x0A,
  statistics = 0x0B,
  metadata = 0x0C,
  metadata_index = 0x0D,
  summary_offset = 0x0E,
  data_end = 0x0F,
};
[[nodiscard]] std::string_view opcode_name(std::uint8_t opcode);

using StringMap = std::map<std::string, std::string>;  // sorted: never a duplicate key

struct Header {
  std::string profile;
  std::string library;
};

struct Schema {
  std::uint16_t id = 0;  // never 0
  std::string name;
  std::string encoding;
  ByteVector data;
  friend bool operator==(const Schema&, const Schema&) = default;
};

struct Channel {
  std::uint16_t id = 0;
  std::uint16_t schema_id = 0;  // 0: no schema
  std::string topic;
  std::string message_encoding;
  StringMap metadata;
  friend bool operator==(const Channel&, const Channel&) = default;
};

// A message as read: `data` points into the file (or the chunk) it came from.
struct MessageView {
  std::uint16_t channel_id = 0;
  std::uint32_t sequence = 0;
  std::uint64_t log_time = 0;
  std::uint64_t publish_time = 0;
  Bytes data;
};

struct ChunkHeader {  // the Chunk record without its payload
  std::uint64_t message_start_time = 0;
  std::uint64_t message_end_time = 0;
  std::uint64_t uncompressed_size = 0;
  std::uint32_t uncompressed_crc = 0;
  std::string compression;
  Bytes records;  // as stored (compressed unless compression is "")
};

struct MessageIndexEntry {
  std::uint64_t log_time = 0;
  std::uint64_t offset = 0;  // of the Message's opcode in the decompressed chunk records
};

struct ChunkIndex {
  std::uint64_t message_start_time = 0;
  std::uint64_t message_end_time = 0;
  std::uint64_t chunk_start_offset = 0;
  std::uint64_t chunk_length = 0;  // whole record, prefix included
  std::map<std::uint16_t, std::uint64_t> message_index_offsets;
  std::uint64_t message_index_length = 0;
  std::string compression;
  std::uint64_t compressed_size = 0;
  std::uint64_t uncompressed_size = 0;
  friend bool operator==(const ChunkIndex&, const ChunkIndex&) = default;
};

struct Statistics {
  std::uint64_t message_count = 0;
  std::uint16_t schema_count = 0;
  std::uint32_t channel_count = 0;
  std::uint32_t attachment_count = 0;
  std::uint32_t metadata_count = 0;
  std::uint32_t chunk_count = 0;
  std::uint64_t message_start_time = 0;
  std::uint64_t message_end_time = 0;
  std::map<std::uint16_t, std::uint64_t> channel_message_counts;
  friend bool operator==(const Statistics&, const Statistics&) = default;
};

struct Metadata {
  std::string name;
  StringMap metadata;
};

struct MetadataIndex {
  std::uint64_t offset = 0;
  std::uint64_t length = 0;  // whole record, prefix included
  std::string name;
};

struct SummaryOffset {
  std::uint8_t group_opcode = 0;
  std::uint64_t group_start = 0;
  std::uint64_t group_length = 0;
};

struct Footer {
  std::uint64_t summary_start = 0;
  std::uint64_t summary_offset_start = 0;
  std::uint32_t summary_crc = 0;
};

// CRC-32/ISO-HDLC as zlib computes it (docs/protocols/mcap.md, "CRCs"); `running` chains: crc(a+b)
// = crc32(b, crc32(a)). Start with 0.
[[nodiscard]] std::uint32_t crc32(Bytes bytes, std::uint32_t running = 0);

// ---- Encoding: appends whole records to a buffer -----------------------------------------

class RecordBuilder {
 public:
  explicit RecordBuilder(ByteVector& out) : out_(out) {}
  // Starts a record; finish() patches its length. Records do not nest.
  void begin(Opcode opcode);
  void finish();

  void u8(std::uint8_t v) { out_.push_back(v); }
  void u16(std::uint16_t v);
  void u32(std::uint32_t v);
  void u64(std::uint64_t v);
  void string(std::string_view s);      // u32 length + bytes
  void bytes_u32(Bytes b);              // u32 length + bytes
  void bytes_u64(Bytes b);              // u64 length + bytes
  void raw(Bytes b);                    // no prefix
  void string_map(const StringMap& m);  // Map<String,String>
  void u16_u64_map(const std::map<std::uint16_t, std::uint64_t>& m);

 private:
  ByteVector& out_;
  std::size_t record_start_ = 0;
  bool open_ = false;
};

void encode(RecordBuilder& b, const Header& r);
void encode(RecordBuilder& b, const Schema& r);
void encode(RecordBuilder& b, const Channel& r);
void encode(RecordBuilder& b, const ChunkIndex& r);
void encode(RecordBuilder& b, const Statistics& r);
void encode(RecordBuilder& b, const Metadata& r);
void encode(RecordBuilder& b, const MetadataIndex& r);
void encode(RecordBuilder& b, const SummaryOffset& r);
void encode_message(RecordBuilder& b, const MessageView& m);

// ---- Decoding: one record body into a value, or a reason -----------------------------------

// A record as found in a byte range: where it starts, and its body (a view).
struct RecordView {
  std::uint8_t opcode = 0;
  std::uint64_t offset = 0;  // of the opcode byte, relative to the range scanned
  Bytes body;
  [[nodiscard]] std::uint64_t end() const { return offset + kPrefixSize + body.size(); }
};

enum class LexStatus {
  record,     // `record` is complete
  end,        // exactly at the end of the range
  truncated,  // fewer than 9 bytes left, or the body runs past the end
  zero_fill,  // opcode 0x00: preallocated or zero-filled space, not a record
};
struct LexResult {
  LexStatus status = LexStatus::end;
  RecordView record;
};
// The record starting at `offset` in `range`. Never reads outside `range`.
[[nodiscard]] LexResult next_record(Bytes range, std::uint64_t offset);

// Each parse_* returns the value or a one-line reason ("Channel: topic length 400 runs past
// the 28-byte record"). Trailing bytes after the known fields are ignored (docs/protocols/mcap.md,
// "Records").
template <class T>
struct Parsed {
  std::optional<T> value;
  std::string error;
  explicit operator bool() const { return value.has_value(); }
};
[[nodiscard]] Parsed<Header> parse_header(Bytes body);
[[nodiscard]] Parsed<Schema> parse_schema(Bytes body);
[[nodiscard]] Parsed<Channel> parse_channel(Bytes body);
[[nodiscard]] Parsed<MessageView> parse_message(Bytes body);
[[nodiscard]] Parsed<ChunkHeader> parse_chunk(Bytes body);
[[nodiscard]] Parsed<std::vector<MessageIndexEntry>> parse_message_index(Bytes body,
                                                                         std::uint16_t& channel);
[[nodiscard]] Parsed<ChunkIndex> parse_chunk_index(Bytes body);
[[nodiscard]] Parsed<Statistics> parse_statistics(Bytes body);
[[nodiscard]] Parsed<Metadata> parse_metadata(Bytes body);
[[nodiscard]] Parsed<MetadataIndex> parse_metadata_index(Bytes body);
[[nodiscard]] Parsed<SummaryOffset> parse_summary_offset(Bytes body);
[[nodiscard]] Parsed<Footer> parse_footer(Bytes body);
[[nodiscard]] Parsed<std::uint32_t> parse_data_end(Bytes body);

}  // namespace cavemap::protocol::mcap
