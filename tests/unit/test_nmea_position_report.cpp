// The NMEA output's sentences (docs/georeferencing.md): read back through the project's own
// framer and decoder (checksums valid, every field where the documentation says), checked
// against hand-computed text, within NMEA's 82 characters, and with the edge cases of the
// coordinate and heading formats.

#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <vector>

#include "cavemap/protocol/common/stream_decoder.hpp"
#include "cavemap/protocol/nmea/decoder.hpp"
#include "cavemap/protocol/nmea/framer.hpp"
#include "cavemap/protocol/nmea/position_report.hpp"

using namespace cavemap;
using namespace cavemap::protocol;

namespace {

struct Collected final : StreamSink {
  std::vector<Record> records;
  std::uint64_t errors = 0;
  void on_record(Record&& r) override { records.push_back(std::move(r)); }
  void on_decode_error(const Frame&, const DecodeError&) override { ++errors; }
};

// Every sentence through the production framer and decoder, as a reader of the stream would.
Collected read_back(const std::vector<std::string>& sentences, StreamStats* stats = nullptr) {
  StreamDecoder stream(nmea::make_framer(), nmea::make_decoder());
  Collected out;
  for (const std::string& s : sentences) stream.feed(as_bytes(s), {1, 2}, out);
  if (stats != nullptr) *stats = stream.stats();
  return out;
}

nmea::PositionReport gozo() {
  nmea::PositionReport r;
  r.date = {2026, 12, 20};
  r.utc = {(15 * 3600 + 19 * 60 + 35) * 1000 + 270};
  r.lat_deg = 36.0455205751;
  r.lon_deg = 14.1945205751;
  r.height_msl_m = -12.346;
  r.geoid_sep_m = 38.4;
  r.heading_deg = 123.456;
  r.sigma_horizontal_m = 1.25;
  r.sigma_vertical_m = 0.1;
  r.sources = 4;
  return r;
}

template <class T>
std::vector<T> all_of(const std::vector<Record>& records) {
  std::vector<T> out;
  for (const Record& r : records) {
    if (const T* t = std::get_if<T>(&r)) out.push_back(*t);
  }
  return out;
}

}  // namespace

TEST(NmeaPositionReport, SentencesAsDocumented) {
  nmea::PositionSentences which;
  which.sigma_per_hdop_m = 2.5;
  const auto s = nmea::encode_position_report(gozo(), which);
  ASSERT_EQ(s.size(), 4u);
  // 36°02.7312345' N, 14°11.6712345' E to six decimals; quality 6; 4 sources; HDOP 1.25 / 2.5;
  // altitude −12.346 m to centimetres; the geoid separation likewise.
  EXPECT_EQ(s[0].substr(0, s[0].find('*')),
            "$INGGA,151935.27,3602.731235,N,01411.671235,E,6,04,0.50,-12.35,M,38.40,M,,");
  EXPECT_EQ(s[1].substr(0, s[1].find('*')),
            "$INRMC,151935.27,A,3602.731235,N,01411.671235,E,,,201226,,,E");
  EXPECT_EQ(s[2].substr(0, s[2].find('*')), "$INHDT,123.46,T");
  EXPECT_EQ(s[3].substr(0, s[3].find('*')), "$INGST,151935.27,,1.25,1.25,0.0,1.25,1.25,0.10");
  for (const std::string& line : s) {
    EXPECT_LE(line.size(), 82u) << line;
    EXPECT_EQ(line.substr(line.size() - 2), "\r\n");
  }
}

TEST(NmeaPositionReport, TheProjectsDecoderReadsItBackToAMillimetre) {
  StreamStats stats;
  const Collected c = read_back(nmea::encode_position_report(gozo(), {}), &stats);
  EXPECT_EQ(stats.framer.bad_frames, 0u);
  EXPECT_EQ(stats.framer.frames, 4u);
  EXPECT_EQ(c.errors, 0u);
  const auto fixes = all_of<GnssFix>(c.records);
  ASSERT_EQ(fixes.size(), 2u);  // GGA and RMC
  const GnssFix& gga = fixes[0];
  EXPECT_EQ(gga.sentence, "GGA");
  EXPECT_EQ(gga.talker, "IN");
  EXPECT_TRUE(gga.valid);
  EXPECT_EQ(gga.quality, 6);
  EXPECT_EQ(gga.satellites, 4);
  // 1e-6 arc minute is 1.9 mm of latitude.
  EXPECT_NEAR(*gga.lat_deg, 36.0455205751, 1e-6 / 60);
  EXPECT_NEAR(*gga.lon_deg, 14.1945205751, 1e-6 / 60);
  EXPECT_NEAR(*gga.alt_msl_m, -12.346, 0.0051);
  EXPECT_NEAR(*gga.geoid_sep_m, 38.4, 1e-9);
  const GnssFix& rmc = fixes[1];
  EXPECT_EQ(rmc.sentence, "RMC");
  EXPECT_TRUE(rmc.valid);
  EXPECT_EQ(rmc.mode, 'E');
  EXPECT_EQ(rmc.date, (UtcDate{2026, 12, 20}));
  EXPECT_EQ(rmc.utc, (UtcTimeOfDay{(15 * 3600 + 19 * 60 + 35) * 1000 + 270}));
  const auto headings = all_of<GnssHeading>(c.records);
  ASSERT_EQ(headings.size(), 1u);
  EXPECT_DOUBLE_EQ(headings[0].true_deg, 123.46);
  const auto errors = all_of<GnssErrorStats>(c.records);
  ASSERT_EQ(errors.size(), 1u);
  EXPECT_DOUBLE_EQ(*errors[0].sd_lat_m, 1.25);
  EXPECT_DOUBLE_EQ(*errors[0].sd_alt_m, 0.1);
}

TEST(NmeaPositionReport, SouthWestHemispheresAndMinuteRollover) {
  nmea::PositionReport r = gozo();
  r.lat_deg = -20.9999999999;  // 59.99999994': rounds up to the next degree, never "60.000000"
  r.lon_deg = -87.5;
  const auto s = nmea::encode_position_report(r, {});
  EXPECT_NE(s[0].find(",2100.000000,S,08730.000000,W,"), std::string::npos) << s[0];
  const auto fixes = all_of<GnssFix>(read_back(s).records);
  ASSERT_FALSE(fixes.empty());
  EXPECT_NEAR(*fixes[0].lat_deg, -21.0, 1e-9);
  EXPECT_NEAR(*fixes[0].lon_deg, -87.5, 1e-9);
}

TEST(NmeaPositionReport, HeadingIsKeptInZeroTo360AndLeftOutWhenUnknown) {
  nmea::PositionReport r = gozo();
  r.heading_deg = 359.996;  // would print 360.00
  auto s = nmea::encode_position_report(r, {});
  EXPECT_EQ(s[2].substr(0, s[2].find('*')), "$INHDT,0.00,T");
  r.heading_deg = -90.0;
  s = nmea::encode_position_report(r, {});
  EXPECT_EQ(s[2].substr(0, s[2].find('*')), "$INHDT,270.00,T");
  r.heading_deg.reset();
  s = nmea::encode_position_report(r, {});
  ASSERT_EQ(s.size(), 3u);
  for (const auto& line : s) EXPECT_EQ(line.find("HDT"), std::string::npos);
}

TEST(NmeaPositionReport, ChosenSentencesTalkerAndLimits) {
  nmea::PositionSentences which;
  which.talker = "GP";
  which.rmc = which.gst = false;
  nmea::PositionReport r = gozo();
  r.geoid_sep_m.reset();
  r.sources = 250;                // clamped to the field's two digits
  r.sigma_horizontal_m = 1000.0;  // HDOP capped at 99.99
  r.height_msl_m = -123.456;      // a deep ROV stays inside 82 characters
  const auto s = nmea::encode_position_report(r, which);
  ASSERT_EQ(s.size(), 2u);
  EXPECT_EQ(s[0].substr(0, s[0].find('*')),
            "$GPGGA,151935.27,3602.731235,N,01411.671235,E,6,99,99.99,-123.46,M,,M,,");
  EXPECT_LE(s[0].size(), 82u);
  EXPECT_EQ(s[1].substr(0, 6), "$GPHDT");
}

TEST(NmeaPositionReport, TalkerIds) {
  EXPECT_TRUE(nmea::valid_talker("IN"));
  EXPECT_TRUE(nmea::valid_talker("GP"));
  EXPECT_FALSE(nmea::valid_talker("in"));
  EXPECT_FALSE(nmea::valid_talker("GPS"));
  EXPECT_FALSE(nmea::valid_talker(""));
  EXPECT_FALSE(nmea::valid_talker("G1"));
}
