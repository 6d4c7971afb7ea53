// The NMEA framer against the quirks of real receivers (docs/protocols/nmea-kcf.md, "Receiver
// quirks", after gpsd's tests/test_packet.c): leading garbage, binary packets in between, every
// line ending, embedded
// '$', non-printable bytes, bad and lowercase checksums, over-length sentences, any split.

#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "cavemap/protocol/nmea/encoder.hpp"
#include "cavemap/protocol/nmea/framer.hpp"

using namespace cavemap;
using protocol::nmea::NmeaFramer;

namespace {

struct Frames final : protocol::FrameSink {
  std::vector<std::string> text;
  std::vector<std::int64_t> times;
  void on_frame(const protocol::Frame& f) override {
    text.emplace_back(protocol::as_chars(f.bytes));
    times.push_back(f.time.steady_ns);
  }
};

Frames feed_all(NmeaFramer& framer, std::string_view input) {
  Frames out;
  framer.feed(protocol::as_bytes(input), {}, out);
  return out;
}

const std::string kGga =
    "$GPGGA,030719.000,3747.0873,S,17518.8938,E,1,08,1.1,59.9,M,23.7,M,,0000*7D\r\n";
const std::string kRmc =
    "$GPRMC,030719.000,A,3747.0873,S,17518.8938,E,0.69,181.39,311214,,,A*7D\r\n";
const std::string kPkcfr = "$PKCFR,142305.40,12.37,-4.05,18.62,M*3E\r\n";

}  // namespace

TEST(NmeaFramer, ChecksumOfTheReferenceSentences) {
  EXPECT_EQ(protocol::nmea::checksum("GPHDT,274.07,T"), 0x03);
  EXPECT_EQ(protocol::nmea::checksum("PKCFR,142305.40,,,,T"), 0x1F);
  EXPECT_EQ(protocol::nmea::checksum(""), 0x00);
}

TEST(NmeaFramer, ReferenceSentencesFrameWhole) {
  NmeaFramer f;
  const auto out = feed_all(f, kGga + kRmc + kPkcfr);
  EXPECT_EQ(out.text, (std::vector<std::string>{kGga, kRmc, kPkcfr}));
  EXPECT_EQ(f.stats().frames, 3u);
  EXPECT_EQ(f.stats().bad_frames, 0u);
  EXPECT_EQ(f.stats().skipped_bytes, 0u);
}

TEST(NmeaFramer, LeadingGarbageIsSkippedAndCounted) {
  // gpsd test_packet.c: an NMEA packet after 4 bytes of leading garbage.
  NmeaFramer f;
  const std::string vtg = protocol::nmea::finish("GPVTG,308.74,T,,M,0.00,N,0.0,K");
  const auto out = feed_all(f, std::string("\xff\xbf\x00\xbf", 4) + vtg);
  EXPECT_EQ(out.text, (std::vector<std::string>{vtg}));
  EXPECT_EQ(f.stats().skipped_bytes, 4u);
}

TEST(NmeaFramer, BinaryPacketsBetweenSentencesAreSkipped) {
  // A u-blox UBX NAV packet (B5 62 ...) between two sentences; its payload holds a '$' that must
  // not swallow the next real sentence.
  NmeaFramer f;
  const std::string ubx("\xb5\x62\x01\x07\x04\x00\x24\x47\x00\x01\x33\x44", 12);
  const auto out = feed_all(f, kGga + ubx + kRmc);
  EXPECT_EQ(out.text, (std::vector<std::string>{kGga, kRmc}));
  EXPECT_EQ(f.stats().skipped_bytes, ubx.size());
  EXPECT_EQ(f.stats().bad_frames, 1u);  // "$G" then a non-printable byte
  EXPECT_NE(f.last_rejection().find("non-printable byte 0x00"), std::string::npos)
      << f.last_rejection();
}

TEST(NmeaFramer, EveryLineEndingIsAccepted) {
  const std::string body = "$GPHDT,274.07,T*03";
  for (const std::string end : {"\r\n", "\n", "\r\r\n"}) {
    NmeaFramer f;
    const auto out = feed_all(f, body + end + kPkcfr);
    ASSERT_EQ(out.text.size(), 2u) << "ending " << testing::PrintToString(end);
    EXPECT_EQ(out.text[0], body + end);
    EXPECT_EQ(f.stats().skipped_bytes, 0u);
  }
}

TEST(NmeaFramer, BareCarriageReturnEndsASentenceWhenTheNextByteComes) {
  NmeaFramer f;
  Frames out;
  f.feed(protocol::as_bytes("$GPHDT,274.07,T*03\r"), {}, out);
  EXPECT_TRUE(out.text.empty());  // CR LF may still follow
  f.feed(protocol::as_bytes(kPkcfr), {}, out);
  EXPECT_EQ(out.text, (std::vector<std::string>{"$GPHDT,274.07,T*03\r", kPkcfr}));
}

TEST(NmeaFramer, LowercaseChecksumIsAccepted) {
  NmeaFramer f;
  const auto out = feed_all(f, "$PKCFR,142305.40,12.37,-4.05,18.62,M*3e\r\n");
  EXPECT_EQ(out.text.size(), 1u);
}

TEST(NmeaFramer, BadChecksumIsRejectedAndTheStreamContinues) {
  NmeaFramer f;
  const auto out = feed_all(f, "$GPHDT,274.07,T*04\r\n" + kPkcfr);
  EXPECT_EQ(out.text, (std::vector<std::string>{kPkcfr}));
  EXPECT_EQ(f.stats().bad_frames, 1u);
  EXPECT_EQ(f.stats().skipped_bytes, 20u);
  EXPECT_EQ(f.last_rejection(), "bad checksum: got 04, expected 03");
}

TEST(NmeaFramer, EveryMalformedChecksumIsNamed) {
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"$GPHDT,274.07,T\r\n", "no checksum ('*hh' missing)"},
      {"$GPHDT,274.07,T*0\r\n", "checksum field '0' is not two hex digits"},
      {"$GPHDT,274.07,T*031\r\n", "checksum field '031' is not two hex digits"},
      {"$GPHDT,274.07,T*0G\r\n", "checksum field '0G' is not two hex digits"},
      {"$GPHDT,274.07,T*03 \r\n", "checksum field '03 ' is not two hex digits"},
  };
  for (const auto& [input, why] : cases) {
    NmeaFramer f;
    EXPECT_TRUE(feed_all(f, input).text.empty()) << input;
    EXPECT_EQ(f.last_rejection(), why) << input;
    EXPECT_EQ(f.stats().bad_frames, 1u);
    EXPECT_EQ(f.stats().skipped_bytes, input.size());
  }
}

TEST(NmeaFramer, InterspersedSentenceRestartsAtTheEmbeddedDollar) {
  // gpsd test_packet.c "interspersed": a ZDA cut off by a PTNTA that is complete.
  NmeaFramer f;
  const std::string ptnta = protocol::nmea::finish("PTNTA,20000102173852,1,T4,,,6,1,0");
  const std::string cut = "$GPZDA,112533.00,20";
  const auto out = feed_all(f, cut + ptnta);
  EXPECT_EQ(out.text, (std::vector<std::string>{ptnta}));
  EXPECT_EQ(f.stats().bad_frames, 1u);
  EXPECT_EQ(f.stats().skipped_bytes, cut.size());
  EXPECT_EQ(f.last_rejection(), "sentence interrupted by '$' after 19 characters");
}

TEST(NmeaFramer, AisSentencesStartWithAnExclamationMark) {
  NmeaFramer f;
  const std::string ais = protocol::nmea::finish("AIVDM,1,1,,A,13aEOK?P00PD2wVMdLDRhgvL289?,0");
  const std::string ais_line = "!" + ais.substr(1);
  // finish() starts with '$' and computes the same checksum: only the start character differs.
  const auto out = feed_all(f, ais_line);
  EXPECT_EQ(out.text, (std::vector<std::string>{ais_line}));
}

TEST(NmeaFramer, LongSentencesUpToTheBoundAreAcceptedLongerOnesRejected) {
  // 119 characters, like the ISI GRX-1's $INFO (docs/protocols/nmea-kcf.md, "NMEA 0183 framing").
  const auto make = [](std::size_t total) {
    std::string body = "GPTXT,";
    while (body.size() + 4 < total) body += 'x';  // '$' + body + "*hh"
    return protocol::nmea::finish(body);
  };
  for (std::size_t n : {83u, 119u, 130u}) {
    NmeaFramer f;
    const std::string s = make(n);
    ASSERT_EQ(s.size(), n + 2);
    EXPECT_EQ(feed_all(f, s).text.size(), 1u) << n;
  }
  NmeaFramer f;
  const std::string too_long = make(131);
  const auto out = feed_all(f, too_long + kPkcfr);
  EXPECT_EQ(out.text, (std::vector<std::string>{kPkcfr}));
  EXPECT_EQ(f.stats().overruns, 1u);
  EXPECT_EQ(f.stats().skipped_bytes, too_long.size());
  EXPECT_EQ(f.last_rejection(), "longer than 130 characters");
}

TEST(NmeaFramer, NonPrintableByteIsLookedAtAgain) {
  // A CR inside the body ends it (then fails the checksum); a NUL drops the candidate.
  NmeaFramer f;
  const auto out = feed_all(f, std::string("$GPHDT,27\x01", 10) + kPkcfr);
  EXPECT_EQ(out.text, (std::vector<std::string>{kPkcfr}));
  EXPECT_EQ(f.stats().skipped_bytes, 10u);
}

TEST(NmeaFramer, AnySplitGivesTheSameFrames) {
  const std::string input = std::string("\x00\xff junk", 7) + kGga + "$GPHDT,274.07,T*04\r\n" +
                            "$GPHDT,274.07,T*03\n" + std::string("\xb5\x62\x24", 3) + kRmc +
                            "$GPZDA,1$GPHDT,274.07,T*03\r\r\n" + kPkcfr + "$GPGG";
  NmeaFramer whole;
  const auto expected = feed_all(whole, input);
  whole.finish();
  ASSERT_EQ(expected.text.size(), 5u);
  for (std::size_t cut = 0; cut <= input.size(); ++cut) {
    NmeaFramer f;
    Frames out;
    f.feed(protocol::as_bytes(std::string_view(input).substr(0, cut)), {1, 1}, out);
    f.feed(protocol::as_bytes(std::string_view(input).substr(cut)), {2, 2}, out);
    f.finish();
    EXPECT_EQ(out.text, expected.text) << "cut at " << cut;
    EXPECT_EQ(f.stats().skipped_bytes, whole.stats().skipped_bytes) << "cut at " << cut;
    EXPECT_EQ(f.stats().bad_frames, whole.stats().bad_frames) << "cut at " << cut;
  }
  NmeaFramer bytewise;
  Frames out;
  for (char c : input) bytewise.feed(protocol::as_bytes(std::string_view(&c, 1)), {}, out);
  bytewise.finish();
  EXPECT_EQ(out.text, expected.text);
  // Every byte is in a frame or skipped: nothing unaccounted.
  std::size_t framed = 0;
  for (const auto& t : expected.text) framed += t.size();
  EXPECT_EQ(framed + whole.stats().skipped_bytes, input.size());
}

TEST(NmeaFramer, FrameTimeIsThatOfItsFirstByte) {
  NmeaFramer f;
  Frames out;
  f.feed(protocol::as_bytes(kPkcfr.substr(0, 10)), {100, 100}, out);
  f.feed(protocol::as_bytes(kPkcfr.substr(10)), {200, 200}, out);
  ASSERT_EQ(out.times.size(), 1u);
  EXPECT_EQ(out.times[0], 100);
}

TEST(NmeaFramer, ResetForgetsAPartialSentenceFinishCountsIt) {
  NmeaFramer f;
  Frames out;
  f.feed(protocol::as_bytes("$GPHDT,27"), {}, out);
  f.reset();
  f.feed(protocol::as_bytes("4.07,T*03\r\n" + kPkcfr), {}, out);
  EXPECT_EQ(out.text, (std::vector<std::string>{kPkcfr}));
  f.feed(protocol::as_bytes("$GPHDT"), {}, out);
  const auto before = f.stats().skipped_bytes;
  f.finish();
  EXPECT_EQ(f.stats().skipped_bytes, before + 6);
}
