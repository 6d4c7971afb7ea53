// The MCAP writer, reader and recovery against docs/protocols/mcap.md's worked files byte for byte
// (docs/protocols/mcap.md, "Worked examples"), on their own output, truncated at every byte, and on
// damage.

#include <gtest/gtest.h>

#include <fstream>
#include <iterator>
#include <random>

#include <fmt/format.h>

#include "cavemap/protocol/acqlog/mcap_reader.hpp"
#include "cavemap/protocol/acqlog/mcap_recover.hpp"
#include "cavemap/protocol/acqlog/mcap_writer.hpp"
#include "test_support.hpp"

using namespace cavemap::protocol;
using namespace cavemap::protocol::mcap;

namespace {

constexpr std::uint64_t kT = 1700000000000000000ULL;  // docs/protocols/mcap.md, "Worked examples"

ByteVector load(const std::string& name) {
  std::ifstream in(cavemap::test::source_dir() / "tests/unit/data/mcap" / name, std::ios::binary);
  return ByteVector((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
}

struct Msg {
  std::string topic;
  std::uint32_t sequence;
  std::uint64_t log_time;
  std::uint64_t publish_time;
  ByteVector data;
  friend bool operator==(const Msg&, const Msg&) = default;
};

class Collect final : public McapVisitor {
 public:
  void on_message(const MessageView& m, const Channel& c, const MessagePosition&) override {
    messages.push_back({c.topic, m.sequence, m.log_time, m.publish_time,
                        ByteVector(m.data.begin(), m.data.end())});
  }
  void on_issue(const ReadIssue& i) override { issues.push_back(i.message); }
  std::vector<Msg> messages;
  std::vector<std::string> issues;
};

std::vector<Msg> read_all(Bytes file, ScanResult* result = nullptr) {
  Collect c;
  auto r = scan(file, c);
  EXPECT_TRUE(r) << r.error().message;
  if (result != nullptr && r) *result = *r;
  return c.messages;
}

ByteVector bytes(std::string_view s) {
  return ByteVector(s.begin(), s.end());
}

// A file as the log writes it: raw and JSON channels, several chunks, a metadata record.
ByteVector sample_file(std::size_t messages = 40, std::size_t chunk_every = 7) {
  McapWriter w(WriterOptions{"", "cavemap-test", 1 << 20});
  const auto schema =
      w.add_schema("cavemap.head_data", "jsonschema", bytes(R"({"type":"object"})"));
  const auto raw = w.add_channel(0, "/sonar/rx", "application/octet-stream", {{"device", "sonar"}});
  const auto json = w.add_channel(schema, "/sonar/head_data", "json", {});
  w.add_metadata("cavemap.session", {{"file_index", "0"}});
  for (std::size_t i = 0; i < messages; ++i) {
    const ByteVector payload(i % 13 + 1, static_cast<std::uint8_t>(i));
    w.write_message(raw, static_cast<std::uint32_t>(i), kT + i * 1000, 5000 + i, payload);
    if (i % 3 == 0) {
      const std::string j = R"({"type":"head_data","bearing":)" + std::to_string(i) + "}";
      w.write_message(json, static_cast<std::uint32_t>(i / 3), kT + i * 1000 + 1, 5001 + i,
                      as_bytes(j));
    }
    if (i % chunk_every == chunk_every - 1) w.close_chunk();
  }
  w.finish();
  return w.take_output();
}

}  // namespace

TEST(McapCrc, MatchesTheCheckValue) {
  EXPECT_EQ(crc32(as_bytes("123456789")), 0xCBF43926u);
  EXPECT_EQ(crc32(as_bytes("6789"), crc32(as_bytes("12345"))), 0xCBF43926u);
  // A Footer's first 25 bytes with no summary: opcode 02, length 20, two zero u64s
  // (docs/protocols/mcap.md, "Footer values").
  ByteVector footer(25, 0);
  footer[0] = 0x02;
  footer[1] = 20;
  EXPECT_EQ(crc32(footer), 0x6FC4C9B0u);
}

TEST(McapEncode, ReproducesTheConformanceVectorOneMessage) {
  // foxglove/mcap tests/conformance/data/OneMessage (docs/protocols/mcap.md, "The conformance
  // vector OneMessage").
  ByteVector out(kMagic.begin(), kMagic.end());
  RecordBuilder b(out);
  encode(b, Header{"", ""});
  encode(b, Schema{1, "Example", "c", {4, 5, 6}});
  encode(b, Channel{1, 1, "example", "a", {{"foo", "bar"}}});
  const ByteVector data = {1, 2, 3};
  encode_message(b, MessageView{1, 10, 2, 1, data});
  const std::uint32_t crc = crc32(out);
  EXPECT_EQ(crc, 4213219615u);
  b.begin(Opcode::data_end);
  b.u32(crc);
  b.finish();
  b.begin(Opcode::footer);
  b.u64(0);
  b.u64(0);
  b.u32(1875167664u);  // the vector's summary_crc: the "no summary" constant
  b.finish();
  b.raw(kMagic);
  EXPECT_EQ(out, load("one_message.mcap"));
}

TEST(McapEncode, ReproducesTheMinimalFile) {
  // docs/protocols/mcap.md, "A minimal file", byte for byte.
  ByteVector out(kMagic.begin(), kMagic.end());
  RecordBuilder b(out);
  encode(b, Header{"", "acqd-example"});
  encode(b, Schema{1, "acq.Record", "jsonschema", bytes(R"({"type":"object"})")});
  encode(b, Channel{1, 1, "/records", "json", {}});
  encode_message(b, MessageView{1, 0, kT, kT, as_bytes(R"({"v":1})")});
  const std::uint32_t data_crc = crc32(out);
  b.begin(Opcode::data_end);
  b.u32(data_crc);
  b.finish();
  EXPECT_EQ(crc32(Bytes(out).first(172)), 0x9841DEA5u);
  b.begin(Opcode::footer);
  b.u64(0);
  b.u64(0);
  b.u32(0x6FC4C9B0u);  // the constant for "no summary" (docs/protocols/mcap.md, "Footer values")
  b.finish();
  b.raw(kMagic);
  EXPECT_EQ(out, load("minimal.mcap"));
}

TEST(McapRead, ReadsTheThreeReferenceFiles) {
  ScanResult r;
  auto m = read_all(load("minimal.mcap"), &r);
  ASSERT_EQ(m.size(), 1u);
  EXPECT_EQ(m[0], (Msg{"/records", 0, kT, kT, bytes(R"({"v":1})")}));
  EXPECT_TRUE(r.complete);
  EXPECT_TRUE(r.data_section_crc_ok);
  EXPECT_FALSE(r.truncated);
  EXPECT_EQ(r.header->library, "acqd-example");
  EXPECT_TRUE(r.issues.empty());

  m = read_all(load("one_message.mcap"), &r);
  ASSERT_EQ(m.size(), 1u);
  EXPECT_EQ(m[0], (Msg{"example", 10, 2, 1, {1, 2, 3}}));
  EXPECT_EQ(r.channels.at(1).metadata.at("foo"), "bar");
  EXPECT_EQ(r.schemas.at(1).data, (ByteVector{4, 5, 6}));
  EXPECT_TRUE(r.complete);

  m = read_all(load("indexed.mcap"), &r);
  ASSERT_EQ(m.size(), 2u);
  EXPECT_EQ(m[0], (Msg{"/serial/dev0", 0, kT, kT, {0x02, 0x41, 0x0D, 0x0A}}));
  EXPECT_EQ(m[1], (Msg{"/records", 0, kT + 1000, kT + 1000, bytes(R"({"v":1})")}));
  EXPECT_EQ(r.chunks, 1u);
  EXPECT_EQ(r.data_section_crc, 0xD41B55AAu);
  EXPECT_TRUE(r.data_section_crc_ok);
  EXPECT_TRUE(r.complete);
}

TEST(McapRead, ReadsTheIndexedFilesSummary) {
  const ByteVector f = load("indexed.mcap");
  auto s = read_summary(f);
  ASSERT_TRUE(s) << s.error().message;
  EXPECT_TRUE(s->crc_ok);
  EXPECT_EQ(s->footer.summary_start, 418u);
  EXPECT_EQ(s->footer.summary_offset_start, 770u);
  ASSERT_TRUE(s->statistics);
  EXPECT_EQ(s->statistics->message_count, 2u);
  EXPECT_EQ(s->statistics->channel_message_counts,
            (std::map<std::uint16_t, std::uint64_t>{{1, 1}, {2, 1}}));
  ASSERT_EQ(s->chunk_indexes.size(), 1u);
  EXPECT_EQ(s->chunk_indexes[0].chunk_start_offset, 37u);
  EXPECT_EQ(s->chunk_indexes[0].chunk_length, 306u);
  EXPECT_EQ(s->chunk_indexes[0].message_index_offsets,
            (std::map<std::uint16_t, std::uint64_t>{{1, 343}, {2, 374}}));
  EXPECT_EQ(s->chunk_indexes[0].message_index_length, 62u);
  EXPECT_EQ(s->channels.size(), 2u);
  EXPECT_EQ(s->summary_offsets.size(), 4u);

  ByteVector bad = f;
  bad[650] ^= 0x01;  // inside Statistics
  auto s2 = read_summary(bad);
  ASSERT_TRUE(s2);
  EXPECT_FALSE(s2->crc_ok);
}

TEST(McapWriter, WritesAnIndexedFileItsOwnReaderAgreesWith) {
  const ByteVector f = sample_file();
  ScanResult r;
  const auto messages = read_all(f, &r);
  EXPECT_TRUE(r.complete);
  EXPECT_TRUE(r.data_section_crc_ok);
  EXPECT_TRUE(r.issues.empty()) << r.issues.front().message;
  ASSERT_EQ(messages.size(), 40u + 14u);
  EXPECT_EQ(messages[0].topic, "/sonar/rx");
  EXPECT_EQ(messages[1].topic, "/sonar/head_data");
  EXPECT_EQ(messages[2].data, ByteVector(2, 1));
  EXPECT_EQ(messages[2].publish_time, 5001u);

  auto s = read_summary(f);
  ASSERT_TRUE(s) << s.error().message;
  EXPECT_TRUE(s->crc_ok);
  ASSERT_TRUE(s->statistics);
  EXPECT_EQ(s->statistics->message_count, 54u);
  EXPECT_EQ(s->statistics->schema_count, 1u);
  EXPECT_EQ(s->statistics->channel_count, 2u);
  EXPECT_EQ(s->statistics->metadata_count, 1u);
  EXPECT_EQ(s->statistics->chunk_count, 6u);  // 5 full of 7 iterations, then the rest
  EXPECT_EQ(s->statistics->message_start_time, kT);
  EXPECT_EQ(s->statistics->message_end_time, kT + 39 * 1000 + 1);
  ASSERT_EQ(s->chunk_indexes.size(), 6u);
  EXPECT_EQ(s->metadata_indexes.size(), 1u);
  // Data End sits right before the summary (readers look for it there, docs/protocols/mcap.md,
  // "File structure").
  EXPECT_EQ(f[static_cast<std::size_t>(s->footer.summary_start) - kDataEndRecordSize],
            static_cast<std::uint8_t>(Opcode::data_end));

  // Every Message Index entry points at a Message with that log time, on that channel.
  std::size_t indexed = 0;
  for (const ChunkIndex& ci : s->chunk_indexes) {
    const LexResult chunk = next_record(f, ci.chunk_start_offset);
    ASSERT_EQ(chunk.status, LexStatus::record);
    ASSERT_EQ(chunk.record.end() - ci.chunk_start_offset, ci.chunk_length);
    auto header = parse_chunk(chunk.record.body);
    ASSERT_TRUE(header);
    EXPECT_EQ(header.value->message_start_time, ci.message_start_time);
    for (const auto& [channel, offset] : ci.message_index_offsets) {
      const LexResult idx = next_record(f, offset);
      ASSERT_EQ(idx.status, LexStatus::record);
      std::uint16_t ch = 0;
      auto entries = parse_message_index(idx.record.body, ch);
      ASSERT_TRUE(entries);
      EXPECT_EQ(ch, channel);
      for (const MessageIndexEntry& e : *entries.value) {
        const LexResult m = next_record(header.value->records, e.offset);
        ASSERT_EQ(m.status, LexStatus::record);
        auto msg = parse_message(m.record.body);
        ASSERT_TRUE(msg);
        EXPECT_EQ(msg.value->channel_id, channel);
        EXPECT_EQ(msg.value->log_time, e.log_time);
        ++indexed;
      }
    }
  }
  EXPECT_EQ(indexed, 54u);
}

TEST(McapWriter, ClosesAChunkAtItsTargetSize) {
  McapWriter w(WriterOptions{"", "t", 100});
  const auto ch = w.add_channel(0, "/a/rx", "application/octet-stream", {});
  const ByteVector payload(60, 7);
  w.write_message(ch, 0, 1, 1, payload);
  EXPECT_EQ(w.statistics().chunk_count, 0u);
  w.write_message(ch, 1, 2, 2, payload);  // past 100 bytes
  EXPECT_EQ(w.statistics().chunk_count, 1u);
  EXPECT_EQ(w.open_chunk_bytes(), 0u);
  w.close_chunk();  // nothing open: no empty chunk
  EXPECT_EQ(w.statistics().chunk_count, 1u);
}

TEST(McapWriter, TakesTheExactMinimumAndMaximumWhenTheClockStepsBack) {
  McapWriter w(WriterOptions{});
  const auto ch = w.add_channel(0, "/a/rx", "application/octet-stream", {});
  w.write_message(ch, 0, 500, 1, {});
  w.write_message(ch, 1, 100, 2, {});  // NTP stepped back
  w.write_message(ch, 2, 300, 3, {});
  w.finish();
  const ByteVector f = w.take_output();
  auto s = read_summary(f);
  ASSERT_TRUE(s);
  EXPECT_EQ(s->chunk_indexes.at(0).message_start_time, 100u);
  EXPECT_EQ(s->chunk_indexes.at(0).message_end_time, 500u);
  EXPECT_EQ(s->statistics->message_start_time, 100u);
}

TEST(McapRead, EveryTruncationReadsAsAPrefixAndRecovers) {
  const ByteVector full = sample_file(12, 4);
  const auto all = read_all(full);
  for (std::size_t n = 0; n <= full.size(); ++n) {
    const Bytes cut = Bytes(full).first(n);
    Collect c;
    auto r = scan(cut, c);
    if (n < kMagic.size()) {
      EXPECT_FALSE(r) << n;
      continue;
    }
    ASSERT_TRUE(r) << n;
    ASSERT_LE(c.messages.size(), all.size());
    for (std::size_t i = 0; i < c.messages.size(); ++i) ASSERT_EQ(c.messages[i], all[i]) << n;
    if (n < full.size()) {
      EXPECT_FALSE(r->complete) << n;
    }
    EXPECT_LE(r->good_end, n);

    auto plan = plan_recovery(cut, "cavemap-test");
    if (!r->header) {
      EXPECT_FALSE(plan) << n;
      continue;
    }
    ASSERT_TRUE(plan) << n << ": " << plan.error().message;
    if (plan->already_complete) {
      EXPECT_EQ(n, full.size());
      continue;
    }
    const ByteVector fixed = plan->apply(cut);
    EXPECT_EQ(fixed.size(), plan->output_bytes) << n;
    ScanResult fr;
    const auto recovered = read_all(fixed, &fr);
    EXPECT_TRUE(fr.complete) << n;
    EXPECT_TRUE(fr.data_section_crc_ok) << n;
    EXPECT_TRUE(fr.issues.empty()) << n << ": " << fr.issues.front().message;
    EXPECT_EQ(recovered, c.messages) << n;
    auto s = read_summary(fixed);
    ASSERT_TRUE(s) << n << ": " << s.error().message;
    EXPECT_TRUE(s->crc_ok) << n;
    EXPECT_EQ(s->statistics->message_count, recovered.size()) << n;
    EXPECT_EQ(s->statistics->chunk_count, s->chunk_indexes.size()) << n;
    for (const ChunkIndex& ci : s->chunk_indexes) {
      // Every index of a recovered file is whole, including a run the cut went through.
      std::uint64_t len = 0;
      for (const auto& [ch, off] : ci.message_index_offsets) {
        const LexResult idx = next_record(fixed, off);
        ASSERT_EQ(idx.status, LexStatus::record) << n;
        EXPECT_EQ(idx.record.opcode, static_cast<std::uint8_t>(Opcode::message_index));
        len += idx.record.end() - off;
      }
      EXPECT_EQ(len, ci.message_index_length) << n;
      EXPECT_FALSE(ci.message_index_offsets.empty()) << n;
    }
  }
}

TEST(McapRead, ABadChunkCrcIsReportedAndOnlyThatChunkIsSkipped) {
  ByteVector f = sample_file(21, 7);  // 3 chunks of 7 raw + 3 json
  auto s = read_summary(f);
  ASSERT_TRUE(s);
  const ChunkIndex& second = s->chunk_indexes.at(1);
  f[static_cast<std::size_t>(second.chunk_start_offset + second.chunk_length - 3)] ^= 0xFF;
  ScanResult r;
  Collect c;
  auto res = scan(f, c);
  ASSERT_TRUE(res);
  EXPECT_EQ(res->bad_chunks, 1u);
  EXPECT_EQ(res->chunks, 2u);
  EXPECT_EQ(c.messages.size(), 10u + 9u);  // the second chunk's 7 raw + 2 JSON are lost
  ASSERT_FALSE(c.issues.empty());
  EXPECT_NE(c.issues[0].find("CRC"), std::string::npos) << c.issues[0];
  EXPECT_FALSE(res->data_section_crc_ok);  // the whole data section changed too
}

TEST(McapRead, SkipsUnknownOpcodesAndIgnoresPaddingAfterKnownFields) {
  ByteVector out(kMagic.begin(), kMagic.end());
  RecordBuilder b(out);
  encode(b, Header{"", "x"});
  b.begin(static_cast<Opcode>(0x80));  // a private record
  b.u64(42);
  b.finish();
  b.begin(static_cast<Opcode>(0x70));  // a future opcode
  b.finish();
  // A Channel with extra bytes after its known fields (the conformance "padded" variants).
  b.begin(Opcode::channel);
  b.u16(3);
  b.u16(0);
  b.string("/gps/rx");
  b.string("application/octet-stream");
  b.string_map({});
  b.u32(0xDEADBEEF);
  b.finish();
  encode_message(b, MessageView{3, 0, 9, 9, as_bytes("$GP")});
  ScanResult r;
  const auto m = read_all(out, &r);
  ASSERT_EQ(m.size(), 1u);
  EXPECT_EQ(m[0].topic, "/gps/rx");
  EXPECT_TRUE(r.truncated);  // no Data End: an unfinished file
  EXPECT_EQ(r.good_end, out.size());
  EXPECT_TRUE(r.issues.empty());
}

TEST(McapRead, NamesWhatIsWrongWithAMalformedRecord) {
  ByteVector out(kMagic.begin(), kMagic.end());
  RecordBuilder b(out);
  encode(b, Header{"", "x"});
  b.begin(Opcode::channel);
  b.u16(1);
  b.u16(0);
  b.u32(4000000);  // topic length far past the record
  b.finish();
  encode_message(b, MessageView{1, 0, 9, 9, as_bytes("lost")});
  b.begin(Opcode::schema);
  b.u16(0);  // reserved id
  b.string("s");
  b.string("");
  b.bytes_u32({});
  b.finish();
  Collect c;
  auto r = scan(out, c);
  ASSERT_TRUE(r);
  EXPECT_TRUE(c.messages.empty());
  ASSERT_EQ(c.issues.size(), 3u);
  // A definition that does not parse is damage (a recovery leaves it out); a message on a
  // channel never defined is only skipped.
  EXPECT_EQ(c.issues[0],
            "17 bytes unreadable from offset 26 (Channel: topic length 4000000 runs past the "
            "8-byte record); skipped");
  EXPECT_EQ(c.issues[1], "Message on channel 1, not defined before it (record skipped)");
  EXPECT_NE(c.issues[2].find("(Schema: id 0 is reserved); skipped"), std::string::npos)
      << c.issues[2];
  EXPECT_EQ(r->skipped_records, 1u);
  EXPECT_EQ(r->damaged_count, 2u);
}

TEST(McapRead, StopsQuietlyAtZeroFilledSpace) {
  ByteVector f = sample_file(10, 100);
  auto s = read_summary(f);
  ASSERT_TRUE(s);
  const auto keep = static_cast<std::size_t>(s->footer.summary_start - kDataEndRecordSize);
  f.resize(keep);
  f.resize(keep + 4096, 0);  // preallocated space a crash left behind
  ScanResult r;
  const auto m = read_all(f, &r);
  EXPECT_EQ(m.size(), 14u);
  EXPECT_TRUE(r.truncated);
  EXPECT_EQ(r.good_end, keep);
  auto plan = plan_recovery(f, "t");
  ASSERT_TRUE(plan);
  EXPECT_EQ(plan->kept_bytes, keep);
  EXPECT_EQ(plan->torn_tail_bytes, 4096u);
  EXPECT_EQ(plan->dropped_bytes, 4096u);
  EXPECT_TRUE(plan->damaged.empty());
}

// A log whose channels appear as it goes (as the daemon's do): a second device's channel is
// defined after several chunks, so damage there takes its definition.
ByteVector growing_file() {
  McapWriter w(WriterOptions{"", "cavemap-test", 1 << 20});
  const auto raw = w.add_channel(0, "/sonar/rx", "application/octet-stream", {{"device", "sonar"}});
  w.add_metadata("cavemap.session", {{"file_index", "0"}});
  std::uint16_t gps = 0;
  for (std::uint32_t i = 0; i < 120; ++i) {
    w.write_message(raw, i, kT + i * 1000, 7000 + i, ByteVector(i % 29 + 1, 0x5A));
    if (i == 40) {
      const auto schema = w.add_schema("cavemap.fix", "jsonschema", bytes(R"({"type":"object"})"));
      gps = w.add_channel(schema, "/gps/fix", "json", {});
    }
    if (gps != 0 && i % 2 == 0) {
      w.write_message(gps, i / 2, kT + i * 1000 + 1, 7001 + i, as_bytes(R"({"type":"fix"})"));
    }
    if (i % 6 == 5) w.close_chunk();
  }
  w.finish();
  return w.take_output();
}

// The messages of `file` whose chunk is untouched by the bytes at `changed`: a chunk is lost
// to any changed byte but those of its two time fields, which its CRC does not cover and the
// reader does not need.
std::vector<Msg> outside(const ByteVector& file, const std::vector<std::uint64_t>& changed) {
  const auto summary = read_summary(file);
  EXPECT_TRUE(summary);
  struct InChunk final : McapVisitor {
    void on_message(const MessageView& m, const Channel& c, const MessagePosition& p) override {
      at.push_back(p.chunk_offset);
      all.push_back({c.topic, m.sequence, m.log_time, m.publish_time,
                     ByteVector(m.data.begin(), m.data.end())});
    }
    std::vector<std::uint64_t> at;
    std::vector<Msg> all;
  } v;
  EXPECT_TRUE(scan(file, v));
  std::vector<Msg> out;
  for (std::size_t i = 0; i < v.all.size(); ++i) {
    std::uint64_t length = 0;
    for (const ChunkIndex& ci : summary->chunk_indexes) {
      if (ci.chunk_start_offset == v.at[i]) length = ci.chunk_length;
    }
    const std::uint64_t from = v.at[i], times = from + kPrefixSize, to = from + length;
    const bool hit = std::any_of(changed.begin(), changed.end(), [&](std::uint64_t c) {
      return c >= from && c < to && !(c >= times && c < times + 16);
    });
    if (!hit) out.push_back(v.all[i]);
  }
  return out;
}

// A block of zeros (a bad sector, a torn copy) anywhere in the data section of a complete file:
// the scan resynchronises after it and reads every message outside the chunks it touched; the
// recovery keeps exactly those, restores the Channel it took, and reads back clean.
TEST(McapRead, DamageInTheMiddleCostsOnlyTheChunksItTouches) {
  const ByteVector full = growing_file();
  const auto summary = read_summary(full);
  ASSERT_TRUE(summary);
  const std::uint64_t data_end = summary->footer.summary_start - kDataEndRecordSize;
  std::mt19937 rng(5);
  int restored_cases = 0;
  for (const bool garbage : {false, true}) {
    for (const std::uint64_t length : {1u, 9u, 40u, 333u, 1500u}) {
      for (std::uint64_t at = 200; at + length < data_end; at += 97) {
        ByteVector f = full;
        std::vector<std::uint64_t> changed;
        for (std::uint64_t i = at; i < at + length; ++i) {
          auto& b = f[static_cast<std::size_t>(i)];
          const std::uint8_t was = b;
          b = garbage ? static_cast<std::uint8_t>(b ^ (1 + rng() % 255)) : 0;
          if (b != was) changed.push_back(i);
        }
        if (changed.empty()) continue;
        const std::string where =
            fmt::format("{} {} bytes at {}", garbage ? "garbage" : "zeros", length, at);
        ScanResult r;
        const auto got = read_all(f, &r);
        EXPECT_TRUE(r.complete) << where;
        const auto want = outside(full, changed);
        ASSERT_EQ(got.size(), want.size()) << where;
        ASSERT_EQ(got, want) << where;
        if (r.restored_channels > 0) ++restored_cases;

        auto plan = plan_recovery(f, "t");
        ASSERT_TRUE(plan) << where;
        if (plan->already_complete) {
          EXPECT_EQ(got.size(), read_all(full).size()) << where;
          continue;
        }
        const ByteVector fixed = plan->apply(f);
        ScanResult fr;
        const auto recovered = read_all(fixed, &fr);
        EXPECT_TRUE(fr.complete) << where;
        EXPECT_TRUE(fr.issues.empty()) << where << ": " << fr.issues.front().message;
        EXPECT_EQ(recovered, want) << where;
        const auto s = read_summary(fixed);
        ASSERT_TRUE(s) << where;
        EXPECT_TRUE(s->crc_ok);
        EXPECT_EQ(s->statistics->message_count, want.size()) << where;
        // Every chunk of the recovered file is indexed, whole.
        std::uint64_t indexed = 0;
        for (const ChunkIndex& ci : s->chunk_indexes) {
          for (const auto& [ch, off] : ci.message_index_offsets) {
            const LexResult idx = next_record(fixed, off);
            ASSERT_EQ(idx.status, LexStatus::record) << where;
            std::uint16_t channel = 0;
            const auto entries = parse_message_index(idx.record.body, channel);
            ASSERT_TRUE(entries) << where;
            EXPECT_EQ(channel, ch);
            indexed += entries.value->size();
          }
        }
        EXPECT_EQ(indexed, want.size()) << where;
      }
    }
  }
  EXPECT_GT(restored_cases, 0) << "no case took the late Channel's definition";
}

TEST(McapRead, ARecoveredFileLeavesOutABadChunkAndReadsClean) {
  ByteVector f = sample_file(21, 7);
  auto s = read_summary(f);
  ASSERT_TRUE(s);
  const ChunkIndex& second = s->chunk_indexes.at(1);
  f[static_cast<std::size_t>(second.chunk_start_offset + second.chunk_length - 3)] ^= 0xFF;
  ScanResult r;
  const auto got = read_all(f, &r);
  ASSERT_EQ(r.damaged.size(), 1u);
  EXPECT_EQ(r.damaged[0].offset, second.chunk_start_offset);
  EXPECT_EQ(r.damaged[0].length, second.chunk_length + second.message_index_length);
  auto plan = plan_recovery(f, "t");
  ASSERT_TRUE(plan);
  EXPECT_FALSE(plan->already_complete);
  EXPECT_EQ(plan->summary_messages, 28u);
  EXPECT_EQ(plan->messages, 19u);
  ScanResult fr;
  EXPECT_EQ(read_all(plan->apply(f), &fr), got);
  EXPECT_TRUE(fr.complete);
  EXPECT_TRUE(fr.issues.empty());
}

TEST(McapRead, RejectsWhatIsNotMcap) {
  auto r = scan(as_bytes("GIF89a this is not it"));
  ASSERT_FALSE(r);
  EXPECT_EQ(r.error().message, "not an MCAP file: no MCAP magic at offset 0");
  EXPECT_FALSE(scan(as_bytes("\x89MC")));
  EXPECT_FALSE(read_summary(as_bytes("nope")));
  const ByteVector f = sample_file();
  auto unfinished = read_summary(Bytes(f).first(f.size() - 1));
  ASSERT_FALSE(unfinished);
  EXPECT_EQ(unfinished.error().message, "no Footer: the file is unfinished");
}

TEST(McapRead, RefusesSummaryOffsetsOutsideTheFile) {
  ByteVector f = sample_file();
  const std::size_t footer = f.size() - kTrailerSize + kPrefixSize;
  f[footer + 7] = 0x7F;  // summary_start far past the end
  auto s = read_summary(f);
  ASSERT_FALSE(s);
  EXPECT_NE(s.error().message.find("outside the file"), std::string::npos);
}
