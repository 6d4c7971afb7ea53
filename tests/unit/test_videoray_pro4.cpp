// VideoRay Pro 4 (PRO4): the read-request encoder that cannot express a write, packet parsing
// with both XOR checksums, the reply encoder, the framer (every split, resynchronisation,
// extended length, bounds) and the decoder's every path (docs/protocols/videoray.md, "Pro 4").

#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "cavemap/protocol/videoray/pro4.hpp"
#include "cavemap/protocol/videoray/pro4_decoder.hpp"
#include "framer_harness.hpp"

using namespace cavemap;
using namespace cavemap::protocol;
using namespace cavemap::protocol::videoray;
namespace p4 = cavemap::protocol::videoray::pro4;

using cavemap::test::concat;

namespace {

// docs/protocols/videoray.md, "Pro 4", "Worked bytes".
const ByteVector kReadAttitude = parse_hex("FA AF 01 88 66 00 BA 00");
const ByteVector kRead20 = parse_hex("FA AF 01 94 66 00 A6 00");
const ByteVector kReadStatus = parse_hex("FA AF 01 8E 7A 00 A0 00");
const ByteVector kPro4WorkedReply = parse_hex("FD DF 01 80 66 09 CC 01 59 04 D2 04 F1 FF 14 00 90");
const ByteVector kCockpitWrite = parse_hex("FA AF 01 02 00 07 51 00 00 00 00 00 00 00 00");

// A request with any header fields, both checksums right (what a buggy encoder could emit).
ByteVector raw_request(std::uint8_t node, std::uint8_t flags, std::uint8_t addr,
                       const ByteVector& payload) {
  ByteVector b{p4::kRequestSync1,
               p4::kRequestSync2,
               node,
               flags,
               addr,
               static_cast<std::uint8_t>(payload.size())};
  b.push_back(p4::xor_of(b));
  b.insert(b.end(), payload.begin(), payload.end());
  b.push_back(p4::xor_of(b));
  return b;
}

struct Pro4Records final : RecordSink {
  std::vector<RovTelemetry> telemetry;
  void on_record(Record&& r) override { telemetry.push_back(std::get<RovTelemetry>(r)); }
};

ByteVector le16s(std::initializer_list<int> values) {
  ByteVector out;
  for (int v : values) put_u16le(out, static_cast<std::uint16_t>(v));
  return out;
}

}  // namespace

// The read-request encoder ---------------------------------------------------------------------

TEST(Pro4Request, WorkedReadRequests) {
  EXPECT_EQ(p4::csr_read(1, 0x66, 8)->bytes(), kReadAttitude);
  EXPECT_EQ(p4::csr_read(1, 0x66, 20)->bytes(), kRead20);
  EXPECT_EQ(p4::csr_read(1, 0x7A, 14)->bytes(), kReadStatus);
  const auto r = p4::csr_read(1, 0x66, 8);
  EXPECT_EQ(r->node(), 1);
  EXPECT_EQ(r->address(), 0x66);
  EXPECT_EQ(r->count(), 8);
}

TEST(Pro4Request, RefusesEverythingButASingleNodeReadOfAllowedRegisters) {
  for (unsigned node : {0x00u, 0x40u, 0x41u, 0x7Fu, 0x80u, 0x81u, 0xFEu, 0xFFu}) {
    const auto r = p4::csr_read(static_cast<std::uint8_t>(node), 0x66, 8);
    ASSERT_FALSE(r) << int(node);
    EXPECT_NE(r.error().find("single node"), std::string::npos) << r.error();
  }
  EXPECT_FALSE(p4::csr_read(1, 0x66, 0));
  EXPECT_FALSE(p4::csr_read(1, 0x66, 128));
  for (unsigned addr = 0; addr <= 0x0D; ++addr) {
    EXPECT_FALSE(p4::csr_read(1, static_cast<std::uint8_t>(addr), 1)) << addr;
  }
  EXPECT_TRUE(p4::csr_read(1, 0x0E, 1));
  EXPECT_TRUE(p4::csr_read(1, 0xEF, 1));
  EXPECT_FALSE(p4::csr_read(1, 0xEF, 2));  // would reach the custom command register
  for (unsigned addr = 0xF0; addr <= 0xFF; ++addr) {
    EXPECT_FALSE(p4::csr_read(1, static_cast<std::uint8_t>(addr), 1)) << addr;
  }
}

TEST(Pro4Request, EveryFrameTheEncoderCanBuildIsAZeroLengthSingleNodeRead) {
  int built = 0;
  // Every address and length for the ROV's node; for every other node, a grid of them (the
  // whole cube is 16.7 million calls, too slow under the sanitizers).
  for (unsigned node = 0; node <= 0xFF; ++node) {
    const unsigned step = node == p4::kRovNode ? 1 : 7;
    for (unsigned addr = 0; addr <= 0xFF; addr += step) {
      for (unsigned n = 0; n <= 0xFF; n += step) {
        const auto r = p4::csr_read(static_cast<std::uint8_t>(node),
                                    static_cast<std::uint8_t>(addr), static_cast<std::uint8_t>(n));
        if (!r) continue;
        ++built;
        const ByteVector& b = r->bytes();
        ASSERT_EQ(b.size(), p4::kHeaderSize + 1);
        ASSERT_EQ(b[5], 0) << "LENGTH must be 0: a payload is written into the CSR";
        ASSERT_EQ(b[3], 0x80 | n);
        ASSERT_TRUE(p4::is_single_node(b[2]));
        for (unsigned a = addr; a < addr + n; ++a) ASSERT_FALSE(p4::is_forbidden_address(a));
        ASSERT_EQ(b.back(), 0x00);
        ASSERT_TRUE(p4::parse_packet(b));
        ASSERT_TRUE(p4::is_csr_read(b, b[2]));
      }
    }
  }
  EXPECT_GT(built, 0);
}

TEST(Pro4Request, IsCsrReadAdmitsExactlyTheEncodersFrames) {
  // Every well-formed zero-length request header for node 1, and every one with a payload.
  for (unsigned flags = 0; flags <= 0xFF; ++flags) {
    for (unsigned addr = 0; addr <= 0xFF; ++addr) {
      const auto f = static_cast<std::uint8_t>(flags);
      const auto a = static_cast<std::uint8_t>(addr);
      const ByteVector frame = raw_request(1, f, a, {});
      const bool buildable = (f & 0x80) != 0 && p4::csr_read(1, a, f & 0x7F).has_value();
      ASSERT_EQ(p4::is_csr_read(frame, 1), buildable) << hex_dump(frame);
      ASSERT_EQ(p4::why_not_csr_read(frame, 1).empty(), buildable) << hex_dump(frame);
      ASSERT_FALSE(p4::is_csr_read(raw_request(1, f, a, {0x00}), 1));
    }
  }
  // Every single-byte change of a valid read is refused.
  for (std::size_t i = 0; i < kReadAttitude.size(); ++i) {
    for (unsigned v = 0; v <= 0xFF; ++v) {
      ByteVector m = kReadAttitude;
      if (m[i] == v) continue;
      m[i] = static_cast<std::uint8_t>(v);
      ASSERT_FALSE(p4::is_csr_read(m, 1)) << hex_dump(m);
    }
  }
  EXPECT_FALSE(p4::is_csr_read(kCockpitWrite, 1));
  EXPECT_FALSE(p4::is_csr_read(kReadAttitude, 2));  // another node's read
  EXPECT_FALSE(p4::is_csr_read(concat({kReadAttitude, kReadAttitude}), 1));
  EXPECT_FALSE(p4::is_csr_read(Bytes(kReadAttitude).first(7), 1));
  EXPECT_FALSE(p4::is_csr_read(kPro4WorkedReply, 1));
  EXPECT_FALSE(p4::is_csr_read({}, 1));
}

TEST(Pro4Request, WhyNotSaysWhatTheFrameWouldHaveDone) {
  EXPECT_NE(p4::why_not_csr_read(kCockpitWrite, 1).find("a write: LENGTH 7 at register 0x00"),
            std::string::npos)
      << p4::why_not_csr_read(kCockpitWrite, 1);
  EXPECT_NE(p4::why_not_csr_read(raw_request(1, 0x82, 0xFE, {}), 1).find("forbidden register 0xFE"),
            std::string::npos);
  EXPECT_NE(p4::why_not_csr_read(raw_request(0xFF, 0x88, 0x66, {}), 1).find("single node"),
            std::string::npos);
  EXPECT_NE(p4::why_not_csr_read(raw_request(2, 0x88, 0x66, {}), 1).find("node 0x02"),
            std::string::npos);
  EXPECT_NE(p4::why_not_csr_read(raw_request(1, 0x02, 0x66, {}), 1).find("FLAGS 0x02"),
            std::string::npos);
  EXPECT_NE(p4::why_not_csr_read(parse_hex("01 02 03"), 1).find("not a CSR read"),
            std::string::npos);
  EXPECT_TRUE(p4::why_not_csr_read(kReadAttitude, 1).empty());
}

// Packets ------------------------------------------------------------------------------------

TEST(Pro4Packet, WorkedReplyParsesAndEncodes) {
  auto p = p4::parse_packet(kPro4WorkedReply);
  ASSERT_TRUE(p) << p.error().message;
  EXPECT_TRUE(p->header.response);
  EXPECT_EQ(p->header.node, 1);
  EXPECT_EQ(p->header.flags, 0x80);
  EXPECT_EQ(p->header.address, 0x66);
  EXPECT_EQ(p->header.length, 9u);
  EXPECT_EQ(p->payload[0], p4::kDeviceTypeRov);
  const ByteVector data = le16s({1113, 1234, -15, 20});
  EXPECT_EQ(p4::encode_response(1, 0x80, 0x66, 0x01, data), kPro4WorkedReply);
}

TEST(Pro4Packet, ExtendedLengthRoundTrips) {
  ByteVector data(300);
  for (std::size_t i = 0; i < data.size(); ++i) data[i] = static_cast<std::uint8_t>(i * 7);
  const ByteVector b = p4::encode_response(1, 0x80, 0x00, 0x01, data);
  ASSERT_EQ(b[5], p4::kLengthExtended);
  EXPECT_EQ(read_u16le(b, 7), 301);
  EXPECT_EQ(b[9], b[7] ^ b[8]);
  auto p = p4::parse_packet(b);
  ASSERT_TRUE(p) << p.error().message;
  EXPECT_EQ(p->header.length, 301u);
  EXPECT_EQ(p->payload.size(), 301u);
  EXPECT_EQ(p->payload[300], data[299]);
  // 254 data bytes + the device type make 255, which must use the extended form too.
  EXPECT_EQ(p4::encode_response(1, 0x80, 0x00, 0x01, ByteVector(254))[5], p4::kLengthExtended);
  EXPECT_EQ(p4::encode_response(1, 0x80, 0x00, 0x01, ByteVector(253))[5], 254);
}

TEST(Pro4Packet, EveryErrorNamesWhatIsWrong) {
  const auto message = [](const ByteVector& b) {
    auto p = p4::parse_packet(b);
    return p ? std::string("(parsed)") : p.error().message;
  };
  EXPECT_NE(message(parse_hex("FD DF 01 80 66 00 CC")).find("shorter"), std::string::npos);
  EXPECT_NE(message(parse_hex("FD DE 01 80 66 00 CC 00")).find("sync"), std::string::npos);
  ByteVector bad_header = kPro4WorkedReply;
  bad_header[6] ^= 1;
  EXPECT_NE(message(bad_header).find("header checksum"), std::string::npos);
  ByteVector bad_total = kPro4WorkedReply;
  bad_total.back() ^= 1;
  EXPECT_NE(message(bad_total).find("packet checksum"), std::string::npos);
  ByteVector truncated(kPro4WorkedReply.begin(), kPro4WorkedReply.end() - 1);
  EXPECT_NE(message(truncated).find("announces"), std::string::npos);
  ByteVector extended = p4::encode_response(1, 0x80, 0, 1, ByteVector(300));
  ByteVector bad_ext = extended;
  bad_ext[9] ^= 1;
  EXPECT_NE(message(bad_ext).find("extended length checksum"), std::string::npos);
  EXPECT_NE(message(ByteVector(extended.begin(), extended.begin() + 9)).find("length field"),
            std::string::npos);
  ByteVector huge{0xFD, 0xDF, 0x01, 0x80, 0x00, 0xFF};
  huge.push_back(p4::xor_of(huge));
  put_u16le(huge, 5000);
  huge.push_back(static_cast<std::uint8_t>(huge[7] ^ huge[8]));
  huge.push_back(0);
  EXPECT_NE(message(huge).find("beyond the bound"), std::string::npos);
}

// Framer -------------------------------------------------------------------------------------

TEST(Pro4Framer, EverySplitGivesTheSameFramesAndCounts) {
  ByteVector bad_xsum = kPro4WorkedReply;
  bad_xsum.back() ^= 0x55;
  const ByteVector extended = p4::encode_response(1, 0x80, 0, 1, ByteVector(260, 0xAB));
  const ByteVector input =
      concat({parse_hex("00 FA FA"), kReadAttitude, bad_xsum, kPro4WorkedReply, parse_hex("FD 17"),
              kCockpitWrite, extended, parse_hex("FD DF 01")});
  auto whole_framer = p4::make_framer();
  const auto whole = test::frame_all(*whole_framer, input);
  ASSERT_EQ(whole.frames.size(), 4u);
  EXPECT_EQ(whole.frames[0], kReadAttitude);  // after FA FA: the second FA was tried again
  EXPECT_EQ(whole.frames[1], kPro4WorkedReply);
  EXPECT_EQ(whole.frames[2], kCockpitWrite);
  EXPECT_EQ(whole.frames[3], extended);
  EXPECT_EQ(whole.stats.bad_frames, 1u);
  // 00 and two FA before the read; the bad reply; FD 17; the cut header at the end.
  EXPECT_EQ(whole.stats.skipped_bytes, 3u + bad_xsum.size() + 2u + 3u);
  test::for_every_split(p4::make_framer, input, [&](const test::FramingResult& r, std::size_t k) {
    EXPECT_EQ(r.frames, whole.frames) << "split at " << k;
    EXPECT_TRUE(test::same_stats(r.stats, whole.stats)) << "split at " << k;
  });
  auto bytewise = p4::make_framer();
  EXPECT_EQ(test::frame_in_pieces(*bytewise, input, 1).frames, whole.frames);
}

TEST(Pro4Framer, BadSecondSyncByteIsRetriedAsAFirst) {
  // VideoRay's reference parser loses the packet in `FA FA AF ...` and `FD FA AF ...`.
  for (const char* lead : {"FA", "FD", "FA FD", "FD FD"}) {
    auto f = p4::make_framer();
    const auto r = test::frame_all(*f, concat({parse_hex(lead), kReadAttitude}));
    ASSERT_EQ(r.frames.size(), 1u) << lead;
    EXPECT_EQ(r.frames[0], kReadAttitude);
  }
}

TEST(Pro4Framer, AGoodPacketHiddenInATruncatedOneIsFound) {
  // A reply cut short after its header (the cable moved), then two good packets: the cut
  // header's LENGTH swallows them at first, its checksum fails, and they are found again.
  const ByteVector cut(kPro4WorkedReply.begin(), kPro4WorkedReply.begin() + 8);
  auto f = p4::make_framer();
  test::FrameCollector c;
  f->feed(concat({cut, kReadAttitude, kPro4WorkedReply}), {}, c);
  ASSERT_EQ(c.frames.size(), 2u);
  EXPECT_EQ(c.frames[0].bytes, kReadAttitude);
  EXPECT_EQ(c.frames[1].bytes, kPro4WorkedReply);
  EXPECT_EQ(f->stats().bad_frames, 1u);
  EXPECT_EQ(f->stats().skipped_bytes, cut.size());
}

TEST(Pro4Framer, AtTheEndWhatIsStillBufferedIsSkipped) {
  // A header announcing 200 bytes that never come, followed by a complete read: the framer
  // waits for the 200 bytes; at the end of the input everything buffered counts as skipped
  // (finish() cannot deliver frames), so every byte is accounted for.
  ByteVector lying{0xFD, 0xDF, 0x01, 0x80, 0x00, 200};
  lying.push_back(p4::xor_of(lying));
  auto f = p4::make_framer();
  test::FrameCollector c;
  f->feed(concat({lying, kReadAttitude}), {}, c);
  EXPECT_TRUE(c.frames.empty());  // still waiting for 200 bytes
  f->finish();
  EXPECT_TRUE(c.frames.empty());
  EXPECT_EQ(f->stats().frames, 0u);
  EXPECT_EQ(f->stats().skipped_bytes, lying.size() + kReadAttitude.size());
}

TEST(Pro4Framer, LengthBeyondTheBoundIsAnOverrun) {
  ByteVector huge{0xFD, 0xDF, 0x01, 0x80, 0x00, 0xFF};
  huge.push_back(p4::xor_of(huge));
  put_u16le(huge, 60000);
  huge.push_back(static_cast<std::uint8_t>(huge[7] ^ huge[8]));
  auto f = p4::make_framer();
  const auto r = test::frame_all(*f, concat({huge, kPro4WorkedReply}));
  ASSERT_EQ(r.frames.size(), 1u);
  EXPECT_EQ(r.frames[0], kPro4WorkedReply);
  EXPECT_EQ(r.stats.overruns, 1u);
  EXPECT_EQ(r.stats.skipped_bytes, huge.size());
}

TEST(Pro4Framer, BadExtendedLengthChecksumIsBad) {
  ByteVector e = p4::encode_response(1, 0x80, 0, 1, ByteVector(300));
  e[9] ^= 0xFF;
  auto f = p4::make_framer();
  const auto r = test::frame_all(*f, concat({e, kReadAttitude}));
  ASSERT_EQ(r.frames.size(), 1u);
  EXPECT_GE(r.stats.bad_frames, 1u);
}

TEST(Pro4Framer, GarbageIsSkippedAndBounded) {
  ByteVector junk;
  for (int i = 0; i < 20000; ++i) junk.push_back(static_cast<std::uint8_t>((i * 37) ^ (i >> 3)));
  auto f = p4::make_framer();
  const auto r = test::frame_all(*f, concat({junk, kPro4WorkedReply}));
  ASSERT_FALSE(r.frames.empty());
  EXPECT_EQ(r.frames.back(), kPro4WorkedReply);
  EXPECT_EQ(r.stats.skipped_bytes + kPro4WorkedReply.size() * r.frames.size(),
            junk.size() + kPro4WorkedReply.size());
}

// Decoder ------------------------------------------------------------------------------------

TEST(Pro4Decoder, WorkedReplyBecomesTelemetry) {
  Pro4Options o;
  o.declination_deg = 2.0;
  p4::Decoder d(o);
  Pro4Records out;
  ASSERT_TRUE(d.decode(Frame{kPro4WorkedReply, RxTime{5, 6}}, out));
  ASSERT_EQ(out.telemetry.size(), 1u);
  const RovTelemetry& t = out.telemetry[0];
  EXPECT_EQ(t.source, "pro4");
  EXPECT_DOUBLE_EQ(*t.heading_mag_deg, 123.4);
  EXPECT_DOUBLE_EQ(*t.heading_true_deg, 125.4);
  EXPECT_DOUBLE_EQ(*t.pitch_deg, -1.5);
  EXPECT_DOUBLE_EQ(*t.roll_deg, 2.0);
  EXPECT_NEAR(*t.depth_m, 0.99236, 1e-5);  // (1113 - 1013.25) mbar in sea water
  EXPECT_EQ(*t.raw_depth, 1113);
  EXPECT_EQ(*t.raw_heading, 1234);
  EXPECT_FALSE(t.water_temp_c);
  EXPECT_EQ(t.time, (RxTime{5, 6}));
}

TEST(Pro4Decoder, HeadingScaleDegreesAndFreshWaterAndSurfacePressure) {
  Pro4Options o;
  o.attitude_scale = AngleScale::degrees;
  o.water_density = kFreshWaterDensity;
  o.surface_pressure_mbar = 1000.0;
  p4::Decoder d(o);
  Pro4Records out;
  const ByteVector reply = p4::encode_response(1, 0x80, 0x66, 1, le16s({1098, 359, -5, 7}));
  ASSERT_TRUE(d.decode(Frame{reply, {}}, out));
  EXPECT_DOUBLE_EQ(*out.telemetry[0].heading_mag_deg, 359.0);
  EXPECT_DOUBLE_EQ(*out.telemetry[0].pitch_deg, -5.0);
  EXPECT_NEAR(*out.telemetry[0].depth_m, 98.0 * 100.0 / (1000.0 * 9.80665), 1e-9);
}

TEST(Pro4Decoder, WrongHeadingScaleIsCaught) {
  Pro4Options o;
  o.attitude_scale = AngleScale::degrees;  // but the firmware sends degrees × 10
  p4::Decoder d(o);
  Pro4Records out;
  auto r = d.decode(Frame{kPro4WorkedReply, {}}, out);
  ASSERT_FALSE(r);
  EXPECT_NE(r.error().message.find("heading_scale"), std::string::npos) << r.error().message;
  EXPECT_TRUE(out.telemetry.empty());
}

TEST(Pro4Decoder, NegativeYawIsWrapped) {
  p4::Decoder d(Pro4Options{});
  Pro4Records out;
  ASSERT_TRUE(d.decode(Frame{p4::encode_response(1, 0x80, 0x68, 1, le16s({-900})), {}}, out));
  EXPECT_DOUBLE_EQ(*out.telemetry[0].heading_mag_deg, 270.0);
  EXPECT_FALSE(out.telemetry[0].depth_m);
}

TEST(Pro4Decoder, OutOfRangeValuesAreErrors) {
  p4::Decoder d(Pro4Options{});
  Pro4Records out;
  const auto err = [&](std::uint8_t addr, std::initializer_list<int> values) {
    auto r = d.decode(Frame{p4::encode_response(1, 0x80, addr, 1, le16s(values)), {}}, out);
    return r ? std::string("(decoded)") : r.error().message;
  };
  EXPECT_NE(err(0x68, {3601}).find("heading"), std::string::npos);
  EXPECT_NE(err(0x6A, {901}).find("pitch"), std::string::npos);
  EXPECT_NE(err(0x6C, {-1801}).find("roll"), std::string::npos);
  EXPECT_NE(err(0x7A, {6000}).find("water temperature"), std::string::npos);
  EXPECT_NE(err(0x7A, {-600}).find("water temperature"), std::string::npos);
  EXPECT_TRUE(out.telemetry.empty());
  ByteVector no_type{0xFD, 0xDF, 0x01, 0x80, 0x66, 0x00};
  no_type.push_back(p4::xor_of(no_type));
  no_type.push_back(0);
  auto r = d.decode(Frame{no_type, {}}, out);
  ASSERT_FALSE(r);
  EXPECT_NE(r.error().message.find("device type"), std::string::npos);
  ByteVector bad = kPro4WorkedReply;
  bad.back() ^= 1;
  EXPECT_FALSE(d.decode(Frame{bad, {}}, out));
}

TEST(Pro4Decoder, WaterTemperatureRead) {
  p4::Decoder d(Pro4Options{});
  Pro4Records out;
  ASSERT_TRUE(d.decode(Frame{p4::encode_response(1, 0x80, 0x7A, 1, le16s({1525})), {}}, out));
  ASSERT_EQ(out.telemetry.size(), 1u);
  EXPECT_DOUBLE_EQ(*out.telemetry[0].water_temp_c, 15.25);
  EXPECT_FALSE(out.telemetry[0].heading_mag_deg);
}

TEST(Pro4Decoder, RegistersOnlyPartlyInsideTheReplyAreLeftOut) {
  p4::Decoder d(Pro4Options{});
  Pro4Records out;
  // 0x67..0x69: the high byte of pressure and the low byte of heading only, then pitch whole.
  ASSERT_TRUE(d.decode(
      Frame{p4::encode_response(1, 0x80, 0x69, 1, ByteVector{0x04, 0x10, 0x00}), {}}, out));
  ASSERT_EQ(out.telemetry.size(), 1u);
  EXPECT_FALSE(out.telemetry[0].depth_m);
  EXPECT_FALSE(out.telemetry[0].heading_mag_deg);
  EXPECT_DOUBLE_EQ(*out.telemetry[0].pitch_deg, 1.6);
}

TEST(Pro4Decoder, RepliesWithoutTelemetryOtherNodesAndDevicesYieldNothing) {
  std::vector<std::string> hooked;
  p4::Decoder d(Pro4Options{}, [&](std::string_view c) { hooked.emplace_back(c); });
  Pro4Records out;
  ASSERT_TRUE(d.decode(Frame{p4::encode_response(1, 0x80, 0x20, 1, le16s({1, 2})), {}}, out));
  ASSERT_TRUE(d.decode(Frame{p4::encode_response(2, 0x80, 0x66, 1, le16s({1113})), {}}, out));
  ASSERT_TRUE(d.decode(Frame{p4::encode_response(1, 0x80, 0x66, 0x0A, le16s({1113})), {}}, out));
  ASSERT_TRUE(d.decode(Frame{p4::encode_response(1, 0x01, 0x00, 1, {}), {}}, out));  // an ACK
  EXPECT_TRUE(out.telemetry.empty());
  EXPECT_EQ(d.counters().without_telemetry, 2u);
  EXPECT_EQ(d.counters().other_nodes, 1u);
  EXPECT_EQ(d.counters().other_devices, 1u);
  EXPECT_EQ(std::count(hooked.begin(), hooked.end(), "other_devices"), 1);
}

TEST(Pro4Decoder, RequestsAreCountedNotDecoded) {
  p4::Decoder d(Pro4Options{});
  Pro4Records out;
  ASSERT_TRUE(d.decode(Frame{kReadAttitude, {}}, out));
  ASSERT_TRUE(d.decode(Frame{kCockpitWrite, {}}, out));
  EXPECT_TRUE(out.telemetry.empty());
  EXPECT_EQ(d.counters().requests, 2u);
  EXPECT_EQ(d.counters().writes_seen, 1u);
}

TEST(Pro4Decoder, CockpitsDeviceSpecificRepliesDecodePassively) {
  p4::Decoder d(Pro4Options{});
  Pro4Records out;
  // Type 2, FLAGS echoing the request: heading, pitch, roll, depth (mbar).
  ASSERT_TRUE(
      d.decode(Frame{p4::encode_response(1, 0x02, 0x00, 1, le16s({900, 10, -20, 1213})), {}}, out));
  // Type 3 + water temperature in m°C.
  ASSERT_TRUE(d.decode(
      Frame{p4::encode_response(1, 0x03, 0x00, 1, le16s({1800, 0, 0, 1013, 12500})), {}}, out));
  ASSERT_EQ(out.telemetry.size(), 2u);
  EXPECT_DOUBLE_EQ(*out.telemetry[0].heading_mag_deg, 90.0);
  EXPECT_DOUBLE_EQ(*out.telemetry[0].roll_deg, -2.0);
  EXPECT_NEAR(*out.telemetry[0].depth_m, 199.75 * 100 / (1025 * 9.80665), 1e-9);
  EXPECT_DOUBLE_EQ(*out.telemetry[1].water_temp_c, 12.5);
  // Too short for its type.
  auto r = d.decode(Frame{p4::encode_response(1, 0x02, 0x00, 1, le16s({900, 10})), {}}, out);
  ASSERT_FALSE(r);
  EXPECT_NE(r.error().message.find("expected 8"), std::string::npos) << r.error().message;
}

TEST(Pro4Decoder, ReplyFlagsThatDoNotSayTheTypeFallBackToTheLastRequest) {
  p4::Decoder d(Pro4Options{});
  Pro4Records out;
  ASSERT_TRUE(d.decode(Frame{kCockpitWrite, {}}, out));  // FLAGS 2
  ASSERT_TRUE(
      d.decode(Frame{p4::encode_response(1, 0x00, 0x00, 1, le16s({450, 0, 0, 1013})), {}}, out));
  ASSERT_EQ(out.telemetry.size(), 1u);
  EXPECT_DOUBLE_EQ(*out.telemetry[0].heading_mag_deg, 45.0);
  // An ACK names its own type: no fallback, no telemetry, no error.
  ASSERT_TRUE(d.decode(Frame{p4::encode_response(1, 0x01, 0x00, 1, {}), {}}, out));
  EXPECT_EQ(out.telemetry.size(), 1u);
  EXPECT_EQ(d.counters().without_telemetry, 1u);
}

TEST(Pro4Options, ReadsEveryKey) {
  const auto j = nlohmann::json::parse(R"({"node": 3, "heading_scale": "deg",
    "surface_pressure_mbar": 1005.5, "water": "fresh", "declination_deg": -12})");
  ConfigNode node(j, "devices.rov");
  const Pro4Options o = read_pro4_options(node);
  node.finish();
  EXPECT_EQ(o.node, 3);
  EXPECT_EQ(o.attitude_scale, AngleScale::degrees);
  EXPECT_EQ(o.surface_pressure_mbar, 1005.5);
  EXPECT_EQ(o.water_density, kFreshWaterDensity);
  EXPECT_EQ(o.declination_deg, -12.0);
  for (const char* bad : {R"({"node": 64})", R"({"node": 0})", R"({"heading_scale": "rad"})"}) {
    const auto jb = nlohmann::json::parse(bad);
    ConfigNode nb(jb, "devices.rov");
    EXPECT_THROW((void)read_pro4_options(nb), ConfigError) << bad;
  }
}
