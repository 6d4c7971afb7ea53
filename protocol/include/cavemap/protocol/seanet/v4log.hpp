#pragma once
// SeaNet Pro `.V4LOG` recordings (docs/protocols/seanet.md §13): a reusable reader, no I/O.
//
// A V4LOG file is an 80-byte header, a REGEDIT4 text dump of the Seanet settings, the scanline
// records, a "config" region (one mtBBUserData and one mtVersionData record in the known file),
// an "extra" region, an index of record offsets and one trailing byte. A record is one SeaNet
// packet without its '@', lengths, count byte and LF, behind a u16 length and a Delphi
// TDateTime. The reader yields, in file order:
//
//   on_header(header)      once, validated (magic prefix, offsets in order, bounded settings)
//   on_settings(text)      once, the settings region as it is (bytes, usually CP-1252 text)
//   on_record(record)      per record in the scanline region, then the config region: the
//                          TDateTime, the record bytes, and the SeaNet packet rebuilt from them
//                          (§13 "Rebuilding a SeaNet packet"), which passes seanet::Framer
//
// The parser is incremental: feed the file in chunks of any size (or all at once), then call
// finish(). It stops at the first structural error and says what and where, e.g.
// "V4LOG: record at byte 61435 has length 3, shorter than a record header (15)" or, from
// finish(), "V4LOG: file ends at byte 1200 inside the scanline region (record 2 of 468)".
// Records delivered before an error are good. The extra and index regions are skipped; the
// index is checked for length only.
//
// Typical use (cavemap import-v4log):
//
//   struct Sink : v4log::Sink { void on_record(const v4log::Record& r) override {...} };
//   v4log::Parser parser;  Sink sink;
//   while (read a chunk) if (auto ok = parser.feed(chunk, sink); !ok) fail(ok.error().message);
//   if (auto s = parser.finish(); !s) fail(s.error().message);

#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <tl/expected.hpp>

#include "cavemap/protocol/common/bytes.hpp"
#include "cavemap/protocol/common/rx_time.hpp"

namespace cavemap::protocol::seanet::v4log {

inline constexpr std::size_t kHeaderBytes = 80;
inline constexpr std::string_view kMagicPrefix = "SeaNetV4 Log File V1";
inline constexpr std::size_t kRecordHeaderBytes = 15;      // recLen, TDateTime, 5 packet bytes
inline constexpr std::size_t kMaxSettingsBytes = 1 << 20;  // the known file: 61,355 bytes
// A record is a packet + 1 (§13), and packets are bounded (§1).
inline constexpr std::size_t kMaxRecordBytes = 4096 + 1;
// Days from Delphi's epoch (1899-12-30) to the Unix epoch.
inline constexpr double kTDateTimeUnixEpoch = 25569.0;

struct Header {
  std::string magic;  // the 32-byte field up to its first NUL
  std::uint32_t version = 0;
  std::uint32_t reg_offset = 0;
  std::uint32_t data_offset = 0;
  std::uint32_t scan_lines = 0;
  std::uint32_t config_offset = 0;
  std::uint32_t extra_offset = 0;
  std::uint32_t index_offset = 0;
  std::uint32_t check_offset = 0;
  double log_open = 0.0;  // TDateTime
  double log_close = 0.0;
};

enum class Region : std::uint8_t { scanlines, config };

struct Record {
  Region region = Region::scanlines;
  std::uint64_t file_offset = 0;  // of the record's length field
  std::uint32_t index = 0;        // 0-based, within its region
  double tdatetime = 0.0;
  RxTime time;   // from tdatetime: utc_ns, and steady_ns the same (a log has no monotonic clock)
  Bytes record;  // as in the file; valid only during the callback
  Bytes packet;  // rebuilt SeaNet packet; valid only during the callback
};

struct Error {
  std::string message;
  std::uint64_t offset = 0;  // file offset where the problem was found
};

struct Summary {
  std::uint64_t bytes = 0;
  std::uint32_t scanline_records = 0;
  std::uint32_t config_records = 0;
  std::uint64_t skipped_bytes = 0;  // extra region, index, check byte, gaps between regions
  std::vector<std::string> notes;   // oddities that do not stop reading (count mismatches, ...)
};

class Sink {
 public:
  virtual void on_header(const Header&) {}
  virtual void on_settings(std::string_view) {}
  virtual void on_record(const Record& record) = 0;

 protected:
  ~Sink() = default;
};

[[nodiscard]] tl::expected<Header, Error> parse_header(Bytes first_80_bytes);

class Parser {
 public:
  Parser();
  // Consumes the chunk. After an error every later call returns that same error.
  tl::expected<void, Error> feed(Bytes chunk, Sink& sink);
  // End of file: an error if it ended before the index (or inside anything before it).
  [[nodiscard]] tl::expected<Summary, Error> finish();
  [[nodiscard]] const Summary& summary() const { return summary_; }
  [[nodiscard]] const std::optional<Header>& header() const { return header_; }
  [[nodiscard]] bool failed() const { return error_.has_value(); }

 private:
  enum class Stage { header, gap_to_settings, settings, records, skip_to_end };
  tl::expected<void, Error> fail(std::string message, std::uint64_t offset);
  tl::expected<void, Error> start_stage_after_header(Sink& sink);
  tl::expected<void, Error> finish_record(Sink& sink);
  void advance_regions();
  [[nodiscard]] std::uint64_t region_end() const;
  [[nodiscard]] std::string where(std::uint64_t offset) const;

  Stage stage_ = Stage::header;
  std::uint64_t pos_ = 0;  // file offset of the next byte fed
  std::vector<std::uint8_t> buffer_;
  std::optional<Header> header_;
  Region region_ = Region::scanlines;
  std::uint32_t region_index_ = 0;
  std::uint64_t record_offset_ = 0;
  std::size_t record_length_ = 0;  // 0 until the length field is complete
  ByteVector packet_;
  Summary summary_;
  std::optional<Error> error_;
};

// A whole file in memory, for tools and tests.
struct OwnedRecord {
  Region region = Region::scanlines;
  double tdatetime = 0.0;
  ByteVector packet;
};
struct File {
  Header header;
  std::string settings;
  std::vector<OwnedRecord> records;
  Summary summary;
};
[[nodiscard]] tl::expected<File, Error> parse(Bytes file);

// §13 "Rebuilding a SeaNet packet": the record's packet, or an error if it is not a record.
[[nodiscard]] tl::expected<ByteVector, std::string> rebuild_packet(Bytes record);
// The inverse: the record SeaNet Pro would store for a framed packet at `tdatetime`.
[[nodiscard]] ByteVector record_from_packet(Bytes packet, double tdatetime);

// A file in the layout above, for tests, fuzz seeds and round trips. Offsets are computed; the
// index holds absolute record offsets (the known file's convention is unconfirmed).
[[nodiscard]] ByteVector write(const File& file);

[[nodiscard]] std::int64_t tdatetime_to_unix_ns(double tdatetime);
[[nodiscard]] double unix_ns_to_tdatetime(std::int64_t unix_ns);

}  // namespace cavemap::protocol::seanet::v4log
