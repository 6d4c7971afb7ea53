#pragma once
// An MCAP writer that produces bytes, not files (docs/protocols/mcap.md, "Writing a chunk", "What
// cavemap writes").
//
// The writer appends whole records to an output buffer; the caller takes that buffer and
// appends it to the file (take_output()), so every batch ends on a record boundary and a file
// cut short after any batch is readable. Messages go into chunks (uncompressed: the log is
// written at a few tens of kB/s, and an uncompressed chunk costs no CPU and survives bit rot
// locally); close_chunk() writes the open chunk and its Message Indexes, and the caller calls
// it on its flush timer to bound what a crash can lose. finish() writes Data End (with the
// running CRC of everything before it), the summary (Schema and Channel copies, Statistics,
// Chunk Indexes, Metadata Indexes), the Summary Offsets, the Footer and the magic: a complete,
// indexed file.

#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include "cavemap/protocol/acqlog/mcap_format.hpp"

namespace cavemap::protocol::mcap {

struct WriterOptions {
  std::string profile;              // "" (cavemap follows no ROS profile)
  std::string library = "cavemap";  // Header.library: name and version
  std::size_t chunk_target_bytes =
      1 << 20;  // close a chunk at this size (docs/protocols/mcap.md, "Writing a chunk")
};

// Everything a writer must know to continue a file: how far it is, its running CRC, and what
// the summary will repeat. The recovery builds one from a scan to finish a crashed file.
struct WriterState {
  std::uint64_t position = 0;     // bytes in the file so far
  std::uint32_t running_crc = 0;  // CRC-32 of those bytes
  std::vector<Schema> schemas;
  std::vector<Channel> channels;
  std::vector<ChunkIndex> chunk_indexes;
  std::vector<MetadataIndex> metadata_indexes;
  Statistics statistics;  // schema_count/channel_count are derived at finish
};

class McapWriter {
 public:
  // A new file: the magic and the Header are the first output.
  explicit McapWriter(WriterOptions options);
  // Continues a file that already holds `state.position` bytes (recovery).
  McapWriter(WriterOptions options, WriterState state);

  // Top level (outside chunks), so that each chunk can be decoded on its own
  // (docs/protocols/mcap.md, "What cavemap writes"). Ids are assigned in order from 1.
  std::uint16_t add_schema(std::string name, std::string encoding, ByteVector data);
  std::uint16_t add_channel(std::uint16_t schema_id, std::string topic,
                            std::string message_encoding, StringMap metadata);
  // Metadata must be at top level, outside chunks: the open chunk is closed first.
  void add_metadata(std::string name, StringMap metadata);

  // Into the open chunk; closes it when it reaches the target size. The channel must exist.
  void write_message(std::uint16_t channel_id, std::uint32_t sequence, std::uint64_t log_time,
                     std::uint64_t publish_time, Bytes data);
  // Writes the open chunk (if it holds a message) and its Message Indexes.
  void close_chunk();
  // Closes the file: nothing may be written after this.
  void finish();

  // The bytes produced since the last call, in file order, whole records only.
  [[nodiscard]] ByteVector take_output();
  [[nodiscard]] std::size_t pending_output() const { return output_.size(); }
  [[nodiscard]] std::size_t open_chunk_bytes() const { return chunk_.size(); }
  [[nodiscard]] std::uint64_t position() const { return state_.position; }  // incl. pending
  [[nodiscard]] bool finished() const { return finished_; }
  [[nodiscard]] const Statistics& statistics() const { return state_.statistics; }
  [[nodiscard]] const std::vector<Channel>& channels() const { return state_.channels; }

 private:
  // Appends bytes at the end of the file (output_), keeping position and CRC.
  void emit(const ByteVector& bytes);
  template <class T>
  void emit_encoded(const T& record);

  WriterOptions options_;
  WriterState state_;
  ByteVector output_;
  ByteVector scratch_;
  bool finished_ = false;

  // The open chunk.
  ByteVector chunk_;
  std::uint64_t chunk_start_time_ = 0;
  std::uint64_t chunk_end_time_ = 0;
  bool chunk_has_messages_ = false;
  std::map<std::uint16_t, std::vector<MessageIndexEntry>> chunk_index_entries_;
};

}  // namespace cavemap::protocol::mcap
