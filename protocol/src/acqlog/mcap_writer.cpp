#include "cavemap/protocol/acqlog/mcap_writer.hpp"

#include <algorithm>
#include <stdexcept>

namespace cavemap::protocol::mcap {

McapWriter::McapWriter(WriterOptions options) : options_(std::move(options)) {
  ByteVector start(kMagic.begin(), kMagic.end());
  RecordBuilder b(start);
  encode(b, Header{options_.profile, options_.library});
  emit(start);
}

McapWriter::McapWriter(WriterOptions options, WriterState state)
    : options_(std::move(options)), state_(std::move(state)) {}

void McapWriter::emit(const ByteVector& bytes) {
  output_.insert(output_.end(), bytes.begin(), bytes.end());
  state_.running_crc = crc32(bytes, state_.running_crc);
  state_.position += bytes.size();
}

template <class T>
void McapWriter::emit_encoded(const T& record) {
  scratch_.clear();
  RecordBuilder b(scratch_);
  encode(b, record);
  emit(scratch_);
}

std::uint16_t McapWriter::add_schema(std::string name, std::string encoding, ByteVector data) {
  if (finished_) throw std::logic_error("McapWriter: add_schema after finish");
  const auto id = static_cast<std::uint16_t>(state_.schemas.size() + 1);
  if (id == 0) throw std::length_error("McapWriter: more than 65535 schemas");
  Schema s{id, std::move(name), std::move(encoding), std::move(data)};
  emit_encoded(s);
  state_.schemas.push_back(std::move(s));
  return id;
}

std::uint16_t McapWriter::add_channel(std::uint16_t schema_id, std::string topic,
                                      std::string message_encoding, StringMap metadata) {
  if (finished_) throw std::logic_error("McapWriter: add_channel after finish");
  if (state_.channels.size() >= 0xFFFF) throw std::length_error("McapWriter: too many channels");
  // Ids from 1, as writers conventionally do (0 is legal but easy to mistake for "none").
  const auto id = static_cast<std::uint16_t>(state_.channels.size() + 1);
  Channel c{id, schema_id, std::move(topic), std::move(message_encoding), std::move(metadata)};
  emit_encoded(c);
  state_.channels.push_back(std::move(c));
  return id;
}

void McapWriter::add_metadata(std::string name, StringMap metadata) {
  if (finished_) throw std::logic_error("McapWriter: add_metadata after finish");
  close_chunk();
  const std::uint64_t offset = state_.position;
  Metadata m{std::move(name), std::move(metadata)};
  emit_encoded(m);
  state_.metadata_indexes.push_back({offset, state_.position - offset, m.name});
  ++state_.statistics.metadata_count;
}

void McapWriter::write_message(std::uint16_t channel_id, std::uint32_t sequence,
                               std::uint64_t log_time, std::uint64_t publish_time, Bytes data) {
  if (finished_) throw std::logic_error("McapWriter: write_message after finish");
  if (channel_id == 0 || channel_id > state_.channels.size()) {
    throw std::out_of_range("McapWriter: message on an unknown channel");
  }
  chunk_index_entries_[channel_id].push_back({log_time, chunk_.size()});
  RecordBuilder b(chunk_);
  encode_message(b, MessageView{channel_id, sequence, log_time, publish_time, data});
  // Exact minimum and maximum, not first and last: the UTC clock can step back
  // (docs/protocols/mcap.md, "Timestamps").
  if (!chunk_has_messages_) {
    chunk_start_time_ = chunk_end_time_ = log_time;
    chunk_has_messages_ = true;
  } else {
    chunk_start_time_ = std::min(chunk_start_time_, log_time);
    chunk_end_time_ = std::max(chunk_end_time_, log_time);
  }
  Statistics& st = state_.statistics;
  if (st.message_count == 0) {
    st.message_start_time = st.message_end_time = log_time;
  } else {
    st.message_start_time = std::min(st.message_start_time, log_time);
    st.message_end_time = std::max(st.message_end_time, log_time);
  }
  ++st.message_count;
  ++st.channel_message_counts[channel_id];
  if (chunk_.size() >= options_.chunk_target_bytes) close_chunk();
}

void McapWriter::close_chunk() {
  if (!chunk_has_messages_)
    return;  // never a chunk without messages (docs/protocols/mcap.md, "Writing a chunk")
  ChunkIndex index;
  index.message_start_time = chunk_start_time_;
  index.message_end_time = chunk_end_time_;
  index.chunk_start_offset = state_.position;
  index.compression = "";
  index.compressed_size = chunk_.size();
  index.uncompressed_size = chunk_.size();

  scratch_.clear();
  RecordBuilder b(scratch_);
  b.begin(Opcode::chunk);
  b.u64(chunk_start_time_);
  b.u64(chunk_end_time_);
  b.u64(chunk_.size());
  b.u32(crc32(chunk_));
  b.string("");
  b.u64(chunk_.size());
  b.finish();
  // The length field must count the records that follow the prefix fields; patch it by hand
  // rather than copying the chunk into scratch_.
  const std::uint64_t body = scratch_.size() - kPrefixSize + chunk_.size();
  for (std::size_t i = 0; i < 8; ++i) scratch_[1 + i] = static_cast<std::uint8_t>(body >> (8 * i));
  emit(scratch_);
  emit(chunk_);
  index.chunk_length = state_.position - index.chunk_start_offset;

  const std::uint64_t indexes_start = state_.position;
  for (const auto& [channel, entries] : chunk_index_entries_) {
    index.message_index_offsets[channel] = state_.position;
    scratch_.clear();
    RecordBuilder mb(scratch_);
    mb.begin(Opcode::message_index);
    mb.u16(channel);
    mb.u32(static_cast<std::uint32_t>(16 * entries.size()));
    for (const MessageIndexEntry& e : entries) {
      mb.u64(e.log_time);
      mb.u64(e.offset);
    }
    mb.finish();
    emit(scratch_);
  }
  index.message_index_length = state_.position - indexes_start;
  state_.chunk_indexes.push_back(std::move(index));
  ++state_.statistics.chunk_count;

  chunk_.clear();
  chunk_index_entries_.clear();
  chunk_has_messages_ = false;
}

void McapWriter::finish() {
  if (finished_) return;
  close_chunk();
  {
    scratch_.clear();
    RecordBuilder b(scratch_);
    b.begin(Opcode::data_end);
    b.u32(state_.running_crc);  // CRC of [0, Data End): everything emitted so far
    b.finish();
    emit(scratch_);
  }
  // The summary CRC runs from the summary's first byte through the Footer's
  // summary_offset_start (docs/protocols/mcap.md, "CRCs").
  const std::uint64_t summary_start = state_.position;
  state_.running_crc = 0;

  std::vector<SummaryOffset> offsets;
  auto group = [&](Opcode opcode, auto&& write_all) {
    const std::uint64_t start = state_.position;
    write_all();
    if (state_.position > start) {
      offsets.push_back({static_cast<std::uint8_t>(opcode), start, state_.position - start});
    }
  };
  group(Opcode::schema, [&] {
    for (const Schema& s : state_.schemas) emit_encoded(s);
  });
  group(Opcode::channel, [&] {
    for (const Channel& c : state_.channels) emit_encoded(c);
  });
  Statistics st = state_.statistics;
  st.schema_count = static_cast<std::uint16_t>(state_.schemas.size());
  st.channel_count = static_cast<std::uint32_t>(state_.channels.size());
  group(Opcode::statistics, [&] { emit_encoded(st); });
  group(Opcode::chunk_index, [&] {
    for (const ChunkIndex& i : state_.chunk_indexes) emit_encoded(i);
  });
  group(Opcode::metadata_index, [&] {
    for (const MetadataIndex& i : state_.metadata_indexes) emit_encoded(i);
  });
  const std::uint64_t summary_offset_start = state_.position;
  for (const SummaryOffset& o : offsets) emit_encoded(o);

  scratch_.clear();
  RecordBuilder f(scratch_);
  f.begin(Opcode::footer);
  f.u64(summary_start);
  f.u64(summary_offset_start);
  f.u32(0);
  f.finish();
  // The summary CRC covers the Footer's first 25 bytes too, then goes into its last 4.
  const std::uint32_t crc =
      crc32(Bytes(scratch_.data(), kFooterRecordSize - 4), state_.running_crc);
  for (std::size_t i = 0; i < 4; ++i) {
    scratch_[kFooterRecordSize - 4 + i] = static_cast<std::uint8_t>(crc >> (8 * i));
  }
  scratch_.insert(scratch_.end(), kMagic.begin(), kMagic.end());
  emit(scratch_);
  finished_ = true;
}

ByteVector McapWriter::take_output() {
  ByteVector out;
  out.swap(output_);
  return out;
}

}  // namespace cavemap::protocol::mcap
