// The SeaNet Pro .V4LOG reader (docs/protocols/seanet.md §13): the 2005 file's layout reproduced
// number for number, records rebuilt into packets the framer accepts, feeding split at every byte,
// and a clear error for every way a file can be bad or cut short.

#include <gtest/gtest.h>

#include <cmath>

#include "cavemap/protocol/seanet/framer.hpp"
#include "cavemap/protocol/seanet/packet.hpp"
#include "cavemap/protocol/seanet/replies.hpp"
#include "cavemap/protocol/seanet/v4log.hpp"
#include "cavemap/protocol/seanet/wire_format.hpp"
#include "seanet_vectors.hpp"

using namespace cavemap::protocol;
using namespace cavemap::protocol::seanet;
namespace v = cavemap::test::seanet_vectors;

namespace {

constexpr double kOpen2005 = 38534.416666666664;  // 2005-07-01 10:00 UTC as a TDateTime

// The 2005 packet with its bearing changed, so records differ.
ByteVector head_data_at(std::uint16_t bearing) {
  ByteVector p = v::head_data_2005();
  p[40] = static_cast<std::uint8_t>(bearing & 0xFF);
  p[41] = static_cast<std::uint8_t>(bearing >> 8);
  return p;
}

v4log::File small_file(int scanlines = 3, std::string settings =
                                              "REGEDIT4\r\n\r\n[HKEY_CURRENT_"
                                              "USER\\Software\\Tritech]\r\n") {
  v4log::File f;
  f.header.log_open = kOpen2005;
  f.header.log_close = kOpen2005 + 0.01;
  f.settings = std::move(settings);
  for (int i = 0; i < scanlines; ++i) {
    f.records.push_back({v4log::Region::scanlines, kOpen2005 + i * 1e-6,
                         head_data_at(static_cast<std::uint16_t>(3328 + 64 * i))});
  }
  f.records.push_back(
      {v4log::Region::config, kOpen2005, encode_bbuser(make_bbuser_payload(false, false, true))});
  f.records.push_back({v4log::Region::config, kOpen2005, v::version_2005()});
  return f;
}

struct CollectV4Log final : v4log::Sink {
  std::optional<v4log::Header> header;
  std::string settings;
  int settings_calls = 0;
  std::vector<ByteVector> packets;
  std::vector<v4log::Region> regions;
  std::vector<std::uint64_t> offsets;
  std::vector<double> times;
  void on_header(const v4log::Header& h) override { header = h; }
  void on_settings(std::string_view s) override {
    settings = std::string(s);
    ++settings_calls;
  }
  void on_record(const v4log::Record& r) override {
    packets.emplace_back(r.packet.begin(), r.packet.end());
    regions.push_back(r.region);
    offsets.push_back(r.file_offset);
    times.push_back(r.tdatetime);
    EXPECT_EQ(r.record.size(), r.packet.size() + 1);  // §13: recLen = packet length + 1
    EXPECT_EQ(r.time.utc_ns, v4log::tdatetime_to_unix_ns(r.tdatetime));
  }
};

std::string v4log_error_of(const ByteVector& file) {
  auto r = v4log::parse(file);
  return r ? std::string("ok") : r.error().message;
}

void put_u32(ByteVector& b, std::size_t off, std::uint32_t v) {
  for (int i = 0; i < 4; ++i) b[off + static_cast<std::size_t>(i)] = (v >> (8 * i)) & 0xFF;
}

}  // namespace

TEST(SeanetV4Log, TheWriterReproducesThe2005FileLayoutNumberForNumber) {
  // §13: settings 61,355 bytes, 468 records of 688 bytes, one BBUser (264) and one version (25)
  // record in the config region, an index of 468 offsets and one trailing byte: 385,583 bytes.
  v4log::File f = small_file(468, std::string(61435 - 80, 'x'));
  const ByteVector file = v4log::write(f);
  EXPECT_EQ(file.size(), 385583u);
  auto parsed = v4log::parse(file);
  ASSERT_TRUE(parsed) << parsed.error().message;
  const v4log::Header& h = parsed->header;
  EXPECT_EQ(h.magic, "SeaNetV4 Log File V1");
  EXPECT_EQ(h.version, 16u);
  EXPECT_EQ(h.reg_offset, 80u);
  EXPECT_EQ(h.data_offset, 61435u);
  EXPECT_EQ(h.scan_lines, 468u);
  EXPECT_EQ(h.config_offset, 383419u);
  EXPECT_EQ(h.extra_offset, 383710u);
  EXPECT_EQ(h.index_offset, 383710u);
  EXPECT_EQ(h.check_offset, 385582u);
  EXPECT_DOUBLE_EQ(h.log_open, kOpen2005);
  EXPECT_EQ(parsed->records.size(), 470u);
  EXPECT_EQ(parsed->summary.scanline_records, 468u);
  EXPECT_EQ(parsed->summary.config_records, 2u);
  EXPECT_TRUE(parsed->summary.notes.empty());
}

TEST(SeanetV4Log, RecordsRebuildIntoTheOriginalPacketsAndTheyFrame) {
  const v4log::File f = small_file();
  const ByteVector file = v4log::write(f);
  auto parsed = v4log::parse(file);
  ASSERT_TRUE(parsed) << parsed.error().message;
  ASSERT_EQ(parsed->records.size(), f.records.size());
  for (std::size_t i = 0; i < f.records.size(); ++i) {
    EXPECT_EQ(parsed->records[i].packet, f.records[i].packet) << i;
    EXPECT_EQ(parsed->records[i].region, f.records[i].region);
    EXPECT_DOUBLE_EQ(parsed->records[i].tdatetime, f.records[i].tdatetime);
    EXPECT_TRUE(check_framing(parsed->records[i].packet));
  }
  EXPECT_EQ(parsed->records[0].packet.size(), 687u);
  EXPECT_EQ(parsed->records[0].packet[kOffCount], 0x00);  // §13 step 3: head data gets 0
  EXPECT_EQ(parsed->records[4].packet[kOffCount], 0x0E);  // others binLen - 5 (version: 14)
  EXPECT_EQ(parsed->settings, f.settings);
  // The rebuilt packets run through the SeaNet framer as one stream.
  seanet::Framer framer;
  struct Count final : FrameSink {
    int n = 0;
    void on_frame(const Frame&) override { ++n; }
  } count;
  for (const auto& r : parsed->records) framer.feed(r.packet, {}, count);
  EXPECT_EQ(count.n, 5);
  EXPECT_EQ(framer.stats().skipped_bytes, 0u);
}

TEST(SeanetV4Log, RecordOfThe2005HeaderIsThePacketWithoutItsFraming) {
  const ByteVector packet = v::head_data_2005();
  const ByteVector rec = v4log::record_from_packet(packet, kOpen2005);
  ASSERT_EQ(rec.size(), 688u);
  EXPECT_EQ(read_u16le(rec, 0), 688);
  const ByteVector start = v::bytes(v::kRecord2005Start);
  EXPECT_TRUE(std::equal(start.begin(), start.end(), rec.begin() + 10));
  auto back = v4log::rebuild_packet(rec);
  ASSERT_TRUE(back) << back.error();
  EXPECT_EQ(*back, packet);
}

TEST(SeanetV4Log, FeedingSplitAtEveryByteGivesTheSameRecords) {
  const ByteVector file = v4log::write(small_file(2));
  CollectV4Log whole;
  {
    v4log::Parser p;
    ASSERT_TRUE(p.feed(file, whole));
    ASSERT_TRUE(p.finish());
  }
  ASSERT_EQ(whole.packets.size(), 4u);
  for (std::size_t cut = 0; cut <= file.size(); ++cut) {
    v4log::Parser p;
    CollectV4Log c;
    ASSERT_TRUE(p.feed(Bytes(file).first(cut), c)) << cut;
    ASSERT_TRUE(p.feed(Bytes(file).subspan(cut), c)) << cut;
    auto s = p.finish();
    ASSERT_TRUE(s) << cut << ": " << s.error().message;
    ASSERT_EQ(c.packets, whole.packets) << cut;
    EXPECT_EQ(c.settings, whole.settings);
    EXPECT_EQ(c.settings_calls, 1);
    EXPECT_EQ(c.offsets, whole.offsets);
  }
  v4log::Parser p;
  CollectV4Log c;
  for (std::uint8_t b : file) ASSERT_TRUE(p.feed(Bytes(&b, 1), c));
  ASSERT_TRUE(p.finish());
  EXPECT_EQ(c.packets, whole.packets);
  EXPECT_EQ(c.regions,
            (std::vector<v4log::Region>{v4log::Region::scanlines, v4log::Region::scanlines,
                                        v4log::Region::config, v4log::Region::config}));
  EXPECT_EQ(c.offsets[0], whole.header->data_offset);
}

TEST(SeanetV4Log, TDateTimeConversion) {
  EXPECT_EQ(v4log::tdatetime_to_unix_ns(25569.0), 0);
  EXPECT_EQ(v4log::tdatetime_to_unix_ns(25570.5), 86400LL * 1'500'000'000LL);
  // 2005-07-01 10:00:00 UTC = 1120212000 s.
  EXPECT_NEAR(static_cast<double>(v4log::tdatetime_to_unix_ns(kOpen2005)) / 1e9, 1120212000.0,
              0.01);
  EXPECT_NEAR(v4log::unix_ns_to_tdatetime(1120212000LL * 1'000'000'000LL), kOpen2005, 1e-9);
  EXPECT_EQ(v4log::tdatetime_to_unix_ns(std::nan("")), 0);
  EXPECT_EQ(v4log::tdatetime_to_unix_ns(1e300), 0);
}

TEST(SeanetV4Log, EmptyGapAndMissingRegionsAreFine) {
  v4log::File f;
  f.settings = "";
  const ByteVector file = v4log::write(f);  // header, index of 0, check byte
  CollectV4Log c;
  v4log::Parser p;
  ASSERT_TRUE(p.feed(file, c));
  auto s = p.finish();
  ASSERT_TRUE(s) << s.error().message;
  EXPECT_EQ(c.settings_calls, 1);
  EXPECT_TRUE(c.packets.empty());
  // A gap between the header and RegOffset is skipped.
  ByteVector gap = v4log::write(small_file(1));
  gap.insert(gap.begin() + 80, 16, 0xEE);
  for (std::size_t off : {std::size_t{36}, std::size_t{40}, std::size_t{48}, std::size_t{52},
                          std::size_t{56}, std::size_t{60}}) {
    put_u32(gap, off, read_u32le(gap, off) + 16);
  }
  auto parsed = v4log::parse(gap);
  ASSERT_TRUE(parsed) << parsed.error().message;
  EXPECT_EQ(parsed->records.size(), 3u);
}

TEST(SeanetV4Log, BadHeadersAreNamed) {
  EXPECT_EQ(v4log_error_of({}), "V4LOG: the file is empty");
  EXPECT_NE(
      v4log_error_of(ByteVector(40, 0)).find("file ends at byte 40, inside the 80-byte header"),
      std::string::npos);
  ByteVector file = v4log::write(small_file());
  ByteVector magic = file;
  magic[0] = 'X';
  EXPECT_NE(v4log_error_of(magic).find("does not start with \"SeaNetV4 Log File V1\""),
            std::string::npos);
  ByteVector reg = file;
  put_u32(reg, 36, 10);
  EXPECT_NE(v4log_error_of(reg).find("RegOffset 10 points inside the 80-byte header"),
            std::string::npos);
  ByteVector order = file;
  put_u32(order, 48, 100);  // ConfigOffset before DataOffset
  EXPECT_NE(v4log_error_of(order).find("ConfigOffset 100 is before DataOffset"), std::string::npos);
  ByteVector huge = file;
  put_u32(huge, 40, 80 + (2u << 20));
  for (std::size_t off : {std::size_t{48}, std::size_t{52}, std::size_t{56}, std::size_t{60}}) {
    put_u32(huge, off, 80 + (2u << 20));
  }
  EXPECT_NE(v4log_error_of(huge).find("settings region of 2097152 bytes exceeds"),
            std::string::npos);
  auto h = v4log::parse_header(ByteVector(10, 0));
  ASSERT_FALSE(h);
  EXPECT_NE(h.error().message.find("shorter than the 80-byte header"), std::string::npos);
}

TEST(SeanetV4Log, BadRecordsAreNamedWithTheirOffset) {
  const ByteVector file = v4log::write(small_file());
  const std::size_t data = read_u32le(file, 40);
  ByteVector short_rec = file;
  short_rec[data] = 3;
  short_rec[data + 1] = 0;
  EXPECT_NE(v4log_error_of(short_rec).find("record at byte " + std::to_string(data) +
                                           " has length 3, shorter than a record header (15)"),
            std::string::npos);
  ByteVector past = file;
  past[data] = 0xFF;
  past[data + 1] = 0x0F;  // 4095: beyond the scanline region
  EXPECT_NE(v4log_error_of(past).find("runs past the end of the scanline region"),
            std::string::npos);
  // A region whose last bytes cannot hold a record: shrink ConfigOffset by 10 bytes.
  ByteVector stray = file;
  const std::uint32_t config = read_u32le(file, 48);
  put_u32(stray, 48, config + 10);
  put_u32(stray, 52, read_u32le(file, 52) + 10);
  put_u32(stray, 56, read_u32le(file, 56) + 10);
  put_u32(stray, 60, read_u32le(file, 60) + 10);
  stray.insert(stray.begin() + config, 10, 0);
  EXPECT_NE(v4log_error_of(stray).find("the last 10 bytes of the scanline region"),
            std::string::npos);
  // A record longer than any SeaNet packet, in a region large enough to hold it.
  v4log::File big = small_file(8);
  ByteVector too_long = v4log::write(big);
  too_long[data] = 0x02;
  too_long[data + 1] = 0x10;  // 4098
  EXPECT_NE(v4log_error_of(too_long).find("over the 4097-byte bound"), std::string::npos);
  // rebuild_packet's own checks.
  EXPECT_NE(v4log::rebuild_packet(ByteVector(5, 0)).error().find("shorter than a record header"),
            std::string::npos);
  ByteVector rec = v4log::record_from_packet(v::bytes(v::kAlive), 0.0);
  rec[0] = 99;
  EXPECT_NE(v4log::rebuild_packet(rec).error().find("length field 99 differs"), std::string::npos);
  EXPECT_NE(v4log::rebuild_packet(ByteVector(5000, 0)).error().find("exceeds 4097"),
            std::string::npos);
}

TEST(SeanetV4Log, TruncatedFilesSayWhereTheyEnd) {
  const ByteVector file = v4log::write(small_file());
  const std::size_t data = read_u32le(file, 40);
  const std::size_t config = read_u32le(file, 48);
  const std::size_t index = read_u32le(file, 56);
  EXPECT_NE(v4log_error_of(ByteVector(file.begin(), file.begin() + 100))
                .find("file ends at byte 100, inside the settings region"),
            std::string::npos);
  const std::size_t mid_second = data + 688 + 300;
  EXPECT_NE(v4log_error_of(ByteVector(file.begin(), file.begin() + static_cast<long>(mid_second)))
                .find("inside the scanline region (record 2 of 3)"),
            std::string::npos);
  EXPECT_NE(v4log_error_of(ByteVector(file.begin(), file.begin() + static_cast<long>(config + 5)))
                .find("inside the config region"),
            std::string::npos);
  // Records already read before the cut are delivered, and the error's offset is the record's.
  v4log::Parser p;
  CollectV4Log c;
  ASSERT_TRUE(p.feed(Bytes(file).first(mid_second), c));
  EXPECT_EQ(c.packets.size(), 1u);
  auto end = p.finish();
  ASSERT_FALSE(end);
  EXPECT_EQ(end.error().offset, data + 688);
  // Cut inside the index: every record was read, so it is a note, not an error.
  auto cut_index = v4log::parse(Bytes(file).first(index + 2));
  ASSERT_TRUE(cut_index) << cut_index.error().message;
  EXPECT_EQ(cut_index->records.size(), 5u);
  ASSERT_FALSE(cut_index->summary.notes.empty());
  EXPECT_NE(cut_index->summary.notes[0].find("inside the index; every record was read"),
            std::string::npos);
}

TEST(SeanetV4Log, CountMismatchIsANoteAndErrorsStick) {
  ByteVector file = v4log::write(small_file());
  put_u32(file, 44, 7);  // the header claims 7 scanlines
  auto parsed = v4log::parse(file);
  ASSERT_TRUE(parsed);
  bool said = false;
  for (const auto& n : parsed->summary.notes)
    said |= n == "header says 7 scanlines, the file holds 3";
  EXPECT_TRUE(said);
  // After an error every later call returns it.
  ByteVector bad = v4log::write(small_file());
  bad[0] = 'X';
  v4log::Parser p;
  CollectV4Log c;
  auto first = p.feed(bad, c);
  ASSERT_FALSE(first);
  EXPECT_TRUE(p.failed());
  auto again = p.feed(bad, c);
  ASSERT_FALSE(again);
  EXPECT_EQ(again.error().message, first.error().message);
  EXPECT_FALSE(p.finish());
}

TEST(SeanetV4Log, WireFormatYieldsRecordsWithTheirTimesAndReportsErrorsInTheStream) {
  struct Sink final : StreamSink {
    std::vector<Record> records;
    std::vector<std::string> errors;
    void on_record(Record&& r) override { records.push_back(std::move(r)); }
    void on_decode_error(const Frame&, const DecodeError& e) override {
      errors.push_back(e.message);
    }
  };
  auto run = [](const ByteVector& file, std::size_t chunk, Sink& sink) {
    auto pair = make_v4log_pair({});
    StreamDecoder stream(std::move(pair.framer), std::move(pair.decoder));
    for (std::size_t i = 0; i < file.size(); i += chunk) {
      stream.feed(Bytes(file).subspan(i, std::min(chunk, file.size() - i)), {}, sink);
    }
    stream.finish();
    return stream.stats();
  };
  const ByteVector file = v4log::write(small_file());
  for (std::size_t chunk : {std::size_t{1}, std::size_t{100}, file.size()}) {
    Sink good;
    const StreamStats s = run(file, chunk, good);
    ASSERT_EQ(good.records.size(), 5u) << chunk;
    EXPECT_TRUE(good.errors.empty());
    EXPECT_EQ(s.framer.frames, 5u);
    EXPECT_EQ(s.framer.skipped_bytes, 0u);
    const auto& ping = std::get<SonarPing>(good.records[1]);
    EXPECT_EQ(ping.time.utc_ns, v4log::tdatetime_to_unix_ns(kOpen2005 + 1e-6));
    EXPECT_EQ(ping.bearing, 3328 + 64);
    EXPECT_TRUE(std::holds_alternative<SonarBBUser>(good.records[3]));
    EXPECT_TRUE(std::holds_alternative<SonarVersion>(good.records[4]));
  }
  ByteVector bad = file;
  bad[0] = 'X';
  Sink b;
  const StreamStats bs = run(bad, 64, b);
  ASSERT_EQ(b.errors.size(), 1u);
  EXPECT_NE(b.errors[0].find("does not start with"), std::string::npos);
  EXPECT_EQ(bs.framer.skipped_bytes, bad.size());  // nothing of a bad file is used
  EXPECT_EQ(bs.decode_errors, 1u);
  const std::size_t data = read_u32le(file, 40);
  ByteVector bad_record = file;
  bad_record[data + 688] = 3;  // the second record's length
  bad_record[data + 689] = 0;
  Sink r;
  const StreamStats rs = run(bad_record, 4096, r);
  EXPECT_EQ(r.records.size(), 1u);
  ASSERT_EQ(r.errors.size(), 1u);
  EXPECT_NE(r.errors[0].find("has length 3"), std::string::npos);
  EXPECT_EQ(rs.framer.skipped_bytes, bad_record.size() - data - 688);
  Sink t;
  const StreamStats ts =
      run(ByteVector(file.begin(), file.begin() + static_cast<long>(data + 900)), 4096, t);
  EXPECT_EQ(t.records.size(), 1u);
  EXPECT_EQ(ts.framer.bad_frames, 1u);  // cut short: found only at the end, counted
  EXPECT_EQ(ts.framer.skipped_bytes, 900u - 688u);
}
