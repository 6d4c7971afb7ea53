#include "cavemap/protocol/acqlog/mcap_recover.hpp"

#include <algorithm>
#include <utility>

#include <fmt/format.h>

#include "cavemap/protocol/acqlog/mcap_writer.hpp"

namespace cavemap::protocol::mcap {
namespace {

// Builds the recovered file's layout while the scan goes: every record the scanner keeps is
// copied (runs of them as one range), restored definitions are new bytes, and what the summary
// will repeat is collected with the offsets the records have in the new file. Each kept chunk's
// Message Indexes are written from its messages, right after it: byte for byte what the
// writer wrote when they were intact, whole again when damage or a crash cut them.
class Collector final : public McapVisitor {
 public:
  explicit Collector(Bytes file) : file_(file) { keep(0, kMagic.size()); }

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
    seal_run();
    ChunkIndex index;
    index.message_start_time = c.header.message_start_time;
    index.message_end_time = c.header.message_end_time;
    index.chunk_start_offset = out_pos_;  // where on_top_level is about to copy it
    index.chunk_length = c.length;
    index.compression = c.header.compression;
    index.compressed_size = c.header.records.size();
    index.uncompressed_size = c.header.uncompressed_size;
    last_ = std::move(index);
    last_entries_ = std::move(entries_);
    entries_.clear();
    last_intact_.clear();
    chunk_next_ = true;
  }

  void on_message_index(std::uint16_t channel, std::uint64_t offset,
                        std::uint64_t length) override {
    if (last_) {
      last_intact_[channel] =
          file_.subspan(static_cast<std::size_t>(offset), static_cast<std::size_t>(length));
    }
  }

  void on_metadata(const Metadata& m, std::uint64_t, std::uint64_t length) override {
    seal_run();
    metadata_.push_back({out_pos_, length, m.name});
  }

  void on_top_level(const RecordView& rec) override {
    const auto op = static_cast<Opcode>(rec.opcode);
    if (op == Opcode::message_index) return;  // written again by seal_run()
    // Anything but the chunk on_chunk just described ends the last chunk's run.
    if (!(op == Opcode::chunk && std::exchange(chunk_next_, false))) seal_run();
    keep(rec.offset, rec.end() - rec.offset);
  }

  void on_damage(const DamagedRegion&) override { seal_run(); }
  void on_restored_schema(const Schema& s) override {
    seal_run();
    add_record(s);
  }
  void on_restored_channel(const Channel& c) override {
    seal_run();
    add_record(c);
  }

  // Writes the last chunk's Message Indexes after it and files its Chunk Index.
  void seal_run() {
    if (!last_) return;
    ChunkIndex& index = *last_;
    ByteVector out;
    for (const auto& [channel, entries] : last_entries_) {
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
      index.message_index_offsets[channel] = out_pos_ + before;
      const auto intact = last_intact_.find(channel);
      const Bytes written(out.data() + before, out.size() - before);
      if (intact == last_intact_.end() ||
          !std::equal(written.begin(), written.end(), intact->second.begin(),
                      intact->second.end())) {
        ++rebuilt_;
      }
    }
    index.message_index_length = out.size();
    add_bytes(std::move(out));
    chunks_.push_back(std::move(index));
    last_.reset();
  }

  [[nodiscard]] std::uint64_t output_position() const { return out_pos_; }
  [[nodiscard]] std::uint64_t kept_bytes() const { return kept_; }
  [[nodiscard]] std::uint64_t rebuilt() const { return rebuilt_; }

  Statistics stats_;
  std::vector<ChunkIndex> chunks_;
  std::vector<MetadataIndex> metadata_;
  std::vector<RecoveryPiece> pieces_;

 private:
  void keep(std::uint64_t offset, std::uint64_t length) {
    if (!pieces_.empty() && pieces_.back().bytes.empty() &&
        pieces_.back().offset + pieces_.back().length == offset) {
      pieces_.back().length += length;
    } else {
      pieces_.push_back({offset, length, {}});
    }
    out_pos_ += length;
    kept_ += length;
  }
  // New bytes; a copy of the input's own next bytes joins the range before it instead.
  void add_bytes(ByteVector bytes) {
    if (bytes.empty()) return;
    if (!pieces_.empty() && pieces_.back().bytes.empty()) {
      const std::uint64_t next = pieces_.back().offset + pieces_.back().length;
      if (next + bytes.size() <= file_.size() &&
          std::equal(bytes.begin(), bytes.end(),
                     file_.begin() + static_cast<std::ptrdiff_t>(next))) {
        keep(next, bytes.size());
        return;
      }
    }
    out_pos_ += bytes.size();
    pieces_.push_back({0, 0, std::move(bytes)});
  }
  template <class T>
  void add_record(const T& record) {
    ByteVector out;
    RecordBuilder b(out);
    encode(b, record);
    add_bytes(std::move(out));
  }

  Bytes file_;
  std::map<std::uint16_t, std::vector<MessageIndexEntry>> entries_;
  std::optional<ChunkIndex> last_;
  std::map<std::uint16_t, std::vector<MessageIndexEntry>> last_entries_;
  std::map<std::uint16_t, Bytes> last_intact_;  // the input's own Message Indexes of last_
  std::uint64_t out_pos_ = 0;
  std::uint64_t kept_ = 0;
  std::uint64_t rebuilt_ = 0;  // Message Indexes the input did not hold intact
  bool chunk_next_ = false;    // on_chunk was called; its record is the next kept
};

}  // namespace

ByteVector RecoveryPlan::apply(Bytes input) const {
  ByteVector out;
  out.reserve(static_cast<std::size_t>(output_bytes));
  for (const RecoveryPiece& p : pieces) {
    if (p.bytes.empty()) {
      const Bytes range =
          input.subspan(static_cast<std::size_t>(p.offset), static_cast<std::size_t>(p.length));
      out.insert(out.end(), range.begin(), range.end());
    } else {
      out.insert(out.end(), p.bytes.begin(), p.bytes.end());
    }
  }
  return out;
}

tl::expected<RecoveryPlan, ReadError> plan_recovery(Bytes file, std::string library) {
  Collector c(file);
  auto scanned = scan(file, c);
  if (!scanned) return tl::unexpected(scanned.error());
  const ScanResult& s = *scanned;
  RecoveryPlan plan;
  plan.issues = s.issues;
  plan.damaged = s.damaged;
  plan.damaged_bytes = s.damaged_bytes;
  plan.summary_messages = s.summary_messages;
  if (s.complete && s.damaged_count == 0 && s.skipped_records == 0 && s.data_section_crc_ok) {
    const auto summary = read_summary(file);
    if (summary && summary->crc_ok) {
      plan.already_complete = true;
      plan.kept_bytes = plan.output_bytes = file.size();
      plan.messages = s.messages;
      return plan;
    }
  }
  if (!s.header) {
    return tl::unexpected(ReadError{"no complete Header: there is nothing to recover"});
  }
  c.seal_run();
  plan.rebuilt_message_indexes = c.rebuilt();
  if (!s.data_end) {
    // What follows the last record read: an incomplete record, or zero-filled space.
    plan.torn_tail_bytes = file.size() - s.good_end;
  }
  plan.messages = s.messages;
  plan.chunks = c.chunks_.size();
  plan.bad_chunks = s.bad_chunks;
  plan.restored_channels = s.restored_channels;

  WriterState state;
  state.position = c.output_position();
  std::uint32_t crc = 0;
  for (const RecoveryPiece& p : c.pieces_) {
    crc = p.bytes.empty() ? crc32(file.subspan(static_cast<std::size_t>(p.offset),
                                               static_cast<std::size_t>(p.length)),
                                  crc)
                          : crc32(p.bytes, crc);
  }
  state.running_crc = crc;
  for (const auto& [id, schema] : s.schemas) state.schemas.push_back(schema);
  for (const auto& [id, channel] : s.channels) state.channels.push_back(channel);
  state.chunk_indexes = std::move(c.chunks_);
  state.metadata_indexes = std::move(c.metadata_);
  state.statistics = c.stats_;
  state.statistics.chunk_count = static_cast<std::uint32_t>(state.chunk_indexes.size());
  state.statistics.metadata_count = static_cast<std::uint32_t>(state.metadata_indexes.size());

  McapWriter writer(WriterOptions{"", std::move(library), 1 << 20}, std::move(state));
  writer.finish();
  plan.kept_bytes = c.kept_bytes();
  plan.dropped_bytes = file.size() - plan.kept_bytes;
  plan.pieces = std::move(c.pieces_);
  plan.pieces.push_back({0, 0, writer.take_output()});
  for (const RecoveryPiece& p : plan.pieces) plan.output_bytes += p.size();
  return plan;
}

}  // namespace cavemap::protocol::mcap
