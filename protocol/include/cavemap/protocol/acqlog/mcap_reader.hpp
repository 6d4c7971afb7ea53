#pragma once
// Reading MCAP files: a linear scan that works on complete and on unfinished files alike, and
// the summary of a complete file (docs/acquisition-log.md, "Limits the reader enforces").
//
// The input is the whole file as one byte view (the tools map it into memory); everything
// handed to a visitor is a view into it, so no length field ever sizes an allocation. A file
// cut short (crash, power loss) scans up to its last complete record and says it was
// truncated; damage inside the file (a bad chunk CRC, a malformed record, a message on an
// unknown channel) is reported as an issue with its offset and skipped, and the scan goes on.
//
// Damage that breaks the chain of length-prefixed records (a block of zeros or garbage where
// records should be: a bad sector, a torn copy) does not end the scan: it resynchronises on
// the next Chunk whose CRC matches (or the Data End a Footer points at), walking back from it
// to the earliest record from which whole records lead there, and reports the skipped bytes
// as a DamagedRegion. After damage, a message whose Channel record was in the damaged bytes
// gets that Channel (and its Schema) from the summary, when the file has a readable one.

#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include <tl/expected.hpp>

#include "cavemap/protocol/acqlog/mcap_format.hpp"

namespace cavemap::protocol::mcap {

struct ReadError {
  std::string message;  // the file is not MCAP at all ("no MCAP magic at offset 0")
};

struct ReadIssue {
  std::uint64_t offset = 0;  // file offset of the record concerned
  std::string message;
};

// Where a message sits: inside a chunk (offset of the Chunk record, and of the Message within
// the chunk's records, as a Message Index counts it) or at top level.
struct MessagePosition {
  bool in_chunk = false;
  std::uint64_t chunk_offset = 0;
  std::uint64_t offset = 0;
};

// What a good chunk looked like (recovery rebuilds Chunk Indexes from these).
struct ChunkInfo {
  std::uint64_t offset = 0;
  std::uint64_t length = 0;  // the whole record, prefix included
  ChunkHeader header;
};

// Bytes of the data section that could not be read: what broke the record chain (zeros,
// garbage, a record running past the end), or a chunk whose CRC or size does not match, with
// the Message Indexes that belonged to it.
struct DamagedRegion {
  std::uint64_t offset = 0;
  std::uint64_t length = 0;
  std::string why;
};

class McapVisitor {
 public:
  virtual void on_header(const Header&) {}
  virtual void on_schema(const Schema&) {}
  virtual void on_channel(const Channel&) {}
  virtual void on_message(const MessageView&, const Channel&, const MessagePosition&) {}
  virtual void on_metadata(const Metadata&, std::uint64_t /*offset*/, std::uint64_t /*length*/) {}
  // After every message of the chunk was delivered.
  virtual void on_chunk(const ChunkInfo&) {}
  virtual void on_message_index(std::uint16_t /*channel*/, std::uint64_t /*offset*/,
                                std::uint64_t /*length*/) {}
  // Any other top-level record of the data section (before Data End).
  virtual void on_record(const RecordView&) {}
  virtual void on_issue(const ReadIssue&) {}
  // Every top-level record of the data section that was read and kept (not skipped, not part
  // of a damaged region), after its own callback; Data End is not one of them.
  virtual void on_top_level(const RecordView&) {}
  // Bytes skipped as damaged, before the records after them.
  virtual void on_damage(const DamagedRegion&) {}
  // A Schema or Channel whose record was lost to damage, taken from the summary, before the
  // first message that needs it (on_schema / on_channel follow as for any other).
  virtual void on_restored_schema(const Schema&) {}
  virtual void on_restored_channel(const Channel&) {}

 protected:
  ~McapVisitor() = default;
};

struct ScanOptions {
  bool verify_crcs = true;         // chunk CRCs (and the data section CRC when non-zero)
  std::size_t max_issues = 100;    // kept in the result; later ones are only counted
  std::size_t max_damaged = 1000;  // regions kept in the result; later ones are only counted
};

struct ScanResult {
  std::optional<Header> header;
  std::uint64_t file_size = 0;
  bool data_end = false;   // the data section ended with Data End
  bool complete = false;   // ... and the file ends with a Footer and the magic
  bool truncated = false;  // the file stops inside a record, or zero-filled space follows
  // End of the last complete top-level record of the data section (Data End excluded): what
  // a repair keeps.
  std::uint64_t good_end = 0;
  std::optional<std::uint32_t> data_section_crc;  // as stored in Data End
  bool data_section_crc_ok = true;                // false only when stored non-zero and it differs
  std::uint64_t messages = 0;
  std::uint64_t chunks = 0;
  std::uint64_t bad_chunks = 0;       // skipped: bad CRC, bad size, unsupported compression
  std::uint64_t skipped_records = 0;  // malformed records skipped
  std::uint64_t issue_count = 0;      // every issue, including those not kept
  std::vector<ReadIssue> issues;
  std::map<std::uint16_t, Schema> schemas;
  std::map<std::uint16_t, Channel> channels;
  std::vector<DamagedRegion> damaged;  // in file order, bad chunks included (the first few)
  std::uint64_t damaged_count = 0;     // every region, including those not kept
  std::uint64_t damaged_bytes = 0;
  std::uint64_t restored_channels = 0;  // defined from the summary after damage
  // What a readable summary's Statistics count (a complete file): compared with `messages`,
  // the messages damage took.
  std::optional<std::uint64_t> summary_messages;
  std::map<std::uint16_t, std::uint64_t> summary_channel_messages;
};

// Reads the data section in file order. Fails only when the input is not MCAP (no leading
// magic); everything else is in the result.
[[nodiscard]] tl::expected<ScanResult, ReadError> scan(Bytes file, McapVisitor& visitor,
                                                       const ScanOptions& options = {});
[[nodiscard]] tl::expected<ScanResult, ReadError> scan(Bytes file, const ScanOptions& options = {});

struct Summary {
  Footer footer;
  bool crc_ok = true;  // the Footer's summary CRC matched (or was 0)
  std::vector<Schema> schemas;
  std::vector<Channel> channels;
  std::optional<Statistics> statistics;
  std::vector<ChunkIndex> chunk_indexes;
  std::vector<MetadataIndex> metadata_indexes;
  std::vector<SummaryOffset> summary_offsets;
};

// The summary of a complete file; an error names why it cannot be read (no Footer: the file
// is unfinished; a summary record that does not parse; offsets out of range).
[[nodiscard]] tl::expected<Summary, ReadError> read_summary(Bytes file);

// True when the last 37 bytes are a Footer and the magic (docs/protocols/mcap.md, "Files cut
// short").
[[nodiscard]] bool has_trailer(Bytes file);

}  // namespace cavemap::protocol::mcap
