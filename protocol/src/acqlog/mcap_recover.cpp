#include "cavemap/protocol/acqlog/mcap_recover.hpp"

#include <algorithm>

#include <fmt/format.h>

#include "cavemap/protocol/acqlog/mcap_writer.hpp"

namespace cavemap::protocol::mcap {
namespace {

// Collects what the summary will repeat, chunk by chunk.
class Collector final : public McapVisitor {
 public:
  struct PendingChunk {
    ChunkIndex index;
    std::map<std::uint16_t, std::vector<MessageIndexEntry>> entries;
    std::uint64_t run_end = 0;  // end of the Message Index run seen so far
  };

  void on_message(const MessageView& m, const Channel&, const MessagePosition& pos) override {
    Statistics& st = stats_;
    if (st.message_count == 0) {
      st.message_start_time = st.message_end_time = m.log_time;
    } else {
      st.message_start_time = std::min(st.message_start_time, m.log_time);
      st.message_end_time = std::max(st.message_end_time, m.log_time);
    }
    ++st.message_count;
    ++st.channel_message_counts[m.channel_id];
    if (pos.in_chunk) entries_[m.channel_id].push_back({m.log_time, pos.offset});
  }

  void on_chunk(const ChunkInfo& c) override {
    close_run();
    PendingChunk p;
    p.index.message_start_time = c.header.message_start_time;
    p.index.message_end_time = c.header.message_end_time;
    p.index.chunk_start_offset = c.offset;
    p.index.chunk_length = c.length;
    p.index.compression = c.header.compression;
    p.index.compressed_size = c.header.records.size();
    p.index.uncompressed_size = c.header.uncompressed_size;
    p.entries = std::move(entries_);
    p.run_end = c.offset + c.length;
    entries_.clear();
    last_ = std::move(p);
  }

  void on_message_index(std::uint16_t channel, std::uint64_t offset,
                        std::uint64_t length) override {
    if (!last_ || offset != last_->run_end) return;  // not part of the last chunk's run
    last_->index.message_index_offsets[channel] = offset;
    last_->index.message_index_length += length;
    last_->run_end = offset + length;
  }

  void on_metadata(const Metadata& m, std::uint64_t offset, std::uint64_t length) override {
    close_run();
    metadata_.push_back({offset, length, m.name});
  }
  void on_record(const RecordView&) override { close_run(); }

  // A run the file ended inside: the chunk is whole, its indexes are not.
  [[nodiscard]] bool last_run_incomplete() const {
    return last_ && last_->index.message_index_offsets.size() < last_->entries.size();
  }
  [[nodiscard]] std::uint64_t last_chunk_end() const {
    return last_->index.chunk_start_offset + last_->index.chunk_length;
  }
  [[nodiscard]] std::uint64_t last_run_end() const { return last_->run_end; }

  // Rebuilds the last chunk's indexes as they should have been written after it.
  ByteVector rebuild_last_run(std::uint64_t& count) {
    ByteVector out;
    ChunkIndex& index = last_->index;
    index.message_index_offsets.clear();
    std::uint64_t at = last_chunk_end();
    for (const auto& [channel, entries] : last_->entries) {
      const std::size_t before = out.size();
      RecordBuilder b(out);
      b.begin(Opcode::message_index);
      b.u16(channel);
      b.u32(static_cast<std::uint32_t>(16 * entries.size()));
      for (const MessageIndexEntry& e : entries) {
        b.u64(e.log_time);
        b.u64(e.offset);
      }
      b.finish();
      index.message_index_offsets[channel] = at;
      at += out.size() - before;
      ++count;
    }
    index.message_index_length = out.size();
    return out;
  }

  void close_run() {
    if (last_) chunks_.push_back(std::move(last_->index));
    last_.reset();
  }

  Statistics stats_;
  std::vector<ChunkIndex> chunks_;
  std::vector<MetadataIndex> metadata_;

 private:
  std::map<std::uint16_t, std::vector<MessageIndexEntry>> entries_;
  std::optional<PendingChunk> last_;
};

}  // namespace

tl::expected<RecoveryPlan, ReadError> plan_recovery(Bytes file, std::string library) {
  Collector c;
  auto scanned = scan(file, c);
  if (!scanned) return tl::unexpected(scanned.error());
  const ScanResult& s = *scanned;
  RecoveryPlan plan;
  plan.issues = s.issues;
  if (s.complete) {
    plan.already_complete = true;
    plan.keep_bytes = file.size();
    return plan;
  }
  if (!s.header) {
    return tl::unexpected(ReadError{"no complete Header: there is nothing to recover"});
  }

  plan.keep_bytes = s.good_end;
  if (!s.data_end && c.last_run_incomplete() && c.last_run_end() == s.good_end) {
    // Torn inside the Message Index run of the last chunk: keep the chunk, rewrite its run.
    plan.keep_bytes = c.last_chunk_end();
    plan.tail = c.rebuild_last_run(plan.rebuilt_message_indexes);
  }
  c.close_run();
  plan.dropped_bytes = file.size() - plan.keep_bytes;
  plan.messages = s.messages;
  plan.chunks = c.chunks_.size();
  plan.bad_chunks = s.bad_chunks;

  WriterState state;
  state.position = plan.keep_bytes + plan.tail.size();
  state.running_crc =
      crc32(plan.tail, crc32(file.first(static_cast<std::size_t>(plan.keep_bytes))));
  for (const auto& [id, schema] : s.schemas) state.schemas.push_back(schema);
  for (const auto& [id, channel] : s.channels) state.channels.push_back(channel);
  state.chunk_indexes = std::move(c.chunks_);
  state.metadata_indexes = std::move(c.metadata_);
  state.statistics = c.stats_;
  state.statistics.chunk_count = static_cast<std::uint32_t>(state.chunk_indexes.size());
  state.statistics.metadata_count = static_cast<std::uint32_t>(state.metadata_indexes.size());

  McapWriter writer(WriterOptions{"", std::move(library), 1 << 20}, std::move(state));
  writer.finish();
  const ByteVector finish = writer.take_output();
  plan.tail.insert(plan.tail.end(), finish.begin(), finish.end());
  return plan;
}

}  // namespace cavemap::protocol::mcap
