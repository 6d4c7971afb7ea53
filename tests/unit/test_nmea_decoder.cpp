// NMEA sentences into records: the reference's byte strings (docs/protocols/nmea-kcf.md,
// "Sentences", "$PKCFR"; docs/protocols/videoray.md, "Cockpit Data Export"), receiver tolerance
// (empty and missing fields, every talker), and every error path naming what was wrong.

#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "cavemap/protocol/nmea/decoder.hpp"
#include "cavemap/protocol/nmea/encoder.hpp"
#include "cavemap/protocol/nmea/framer.hpp"
#include "cavemap/protocol/record_json.hpp"
#include "nlohmann/json.hpp"

using namespace cavemap;
using namespace cavemap::protocol;

namespace {

struct Out final : RecordSink {
  std::vector<Record> records;
  void on_record(Record&& r) override { records.push_back(std::move(r)); }
};

struct Decoded {
  std::vector<Record> records;
  std::string error;  // empty: decoded
};

// Decodes one line through a fresh decoder, or through `d` to keep its state.
Decoded decode(std::string_view line, nmea::NmeaDecoder& d) {
  Out out;
  auto r = d.decode(Frame{as_bytes(line), {7, 8}}, out);
  return {std::move(out.records), r ? std::string() : r.error().message};
}
Decoded decode(std::string_view line) {
  nmea::NmeaDecoder d;
  return decode(line, d);
}
template <class T>
T only(std::string_view line) {
  const Decoded d = decode(line);
  EXPECT_EQ(d.error, "") << line;
  EXPECT_EQ(d.records.size(), 1u) << line;
  if (d.records.size() != 1 || !std::holds_alternative<T>(d.records[0])) {
    ADD_FAILURE() << "not the expected record type: " << line;
    return T{};
  }
  return std::get<T>(d.records[0]);
}
std::string error_of(std::string_view body) {
  const Decoded d = decode(nmea::finish(body));
  EXPECT_TRUE(d.records.empty()) << body;
  return d.error;
}

}  // namespace

TEST(NmeaDecoder, GgaOfTheBu353S4Log) {
  const auto f = only<GnssFix>(
      "$GPGGA,030719.000,3747.0873,S,17518.8938,E,1,08,1.1,59.9,M,23.7,M,,0000*7D\r\n");
  EXPECT_EQ(f.sentence, "GGA");
  EXPECT_EQ(f.talker, "GP");
  EXPECT_EQ(f.time, (RxTime{7, 8}));
  ASSERT_TRUE(f.utc);
  EXPECT_EQ(f.utc->ms, ((3 * 60 + 7) * 60 + 19) * 1000);
  // gpsd's own figures for these bytes (docs/protocols/nmea-kcf.md, "Sentences").
  EXPECT_NEAR(*f.lat_deg, -37.784788333, 1e-9);
  EXPECT_NEAR(*f.lon_deg, 175.314896667, 1e-9);
  EXPECT_EQ(f.quality, 1);
  EXPECT_TRUE(f.valid);
  EXPECT_EQ(f.satellites, 8);
  EXPECT_DOUBLE_EQ(*f.hdop, 1.1);
  EXPECT_DOUBLE_EQ(*f.alt_msl_m, 59.9);
  EXPECT_NEAR(*f.alt_msl_m + *f.geoid_sep_m, 83.6, 1e-9);  // gpsd's altHAE
  EXPECT_FALSE(f.date);                                    // no RMC yet
  const auto j = to_json(f);
  EXPECT_EQ(j["type"], "fix");
  EXPECT_EQ(j["time"], "03:07:19.000");
  EXPECT_EQ(j["quality"], 1);
  EXPECT_EQ(j["sats"], 8);
  EXPECT_EQ(j["alt_msl"], 59.9);
}

TEST(NmeaDecoder, RmcOfTheBu353S4Log) {
  const auto f =
      only<GnssFix>("$GPRMC,030719.000,A,3747.0873,S,17518.8938,E,0.69,181.39,311214,,,A*7D\r\n");
  EXPECT_EQ(f.sentence, "RMC");
  EXPECT_TRUE(f.valid);
  EXPECT_EQ(f.date, (UtcDate{2014, 12, 31}));
  EXPECT_NEAR(*f.speed_mps, 0.355, 5e-4);  // gpsd: 0.355 m/s
  EXPECT_DOUBLE_EQ(*f.course_deg, 181.39);
  EXPECT_FALSE(f.magvar_deg);  // the S4 leaves the field empty
  EXPECT_EQ(f.mode, 'A');
  const auto j = to_json(f);
  EXPECT_EQ(j["date"], "2014-12-31");
  EXPECT_TRUE(j.contains("speed_mps"));
  EXPECT_TRUE(j.contains("course_deg"));
}

TEST(NmeaDecoder, RmcMagneticVariationIsEastPositive) {
  const auto west = only<GnssFix>(
      nmea::finish("GPRMC,123519,A,4807.038,N,01131.000,E,022.4,084.4,230394,003.1,W"));
  EXPECT_DOUBLE_EQ(*west.magvar_deg, -3.1);
  EXPECT_EQ(west.date, (UtcDate{1994, 3, 23}));
  EXPECT_FALSE(west.mode);  // NMEA 2.1: no mode field
  const auto east =
      only<GnssFix>(nmea::finish("GNRMC,123519.00,A,4807.038,N,01131.000,E,,,230324,20.5,E,D,V"));
  EXPECT_DOUBLE_EQ(*east.magvar_deg, 20.5);
  EXPECT_EQ(east.talker, "GN");
  // A value without its E/W letter has no sign: dropped, not guessed.
  const auto unsigned_var =
      only<GnssFix>(nmea::finish("GPRMC,123519,A,4807.038,N,01131.000,E,,,230394,003.1,"));
  EXPECT_FALSE(unsigned_var.magvar_deg);
}

TEST(NmeaDecoder, RmcVoidAndModeNotValidAreNotValid) {
  EXPECT_FALSE(only<GnssFix>(nmea::finish("GPRMC,030719.000,V,,,,,,,311214,,,N")).valid);
  EXPECT_FALSE(
      only<GnssFix>(nmea::finish("GPRMC,030719.000,A,3747.0873,S,17518.8938,E,0,0,311214,,,N"))
          .valid);
}

TEST(NmeaDecoder, GgaWithoutFixHasEmptyFieldsNotZeros) {
  const auto f = only<GnssFix>(nmea::finish("GNGGA,000001.00,,,,,0,00,99.99,,,,,,"));
  EXPECT_FALSE(f.valid);
  EXPECT_EQ(f.quality, 0);
  EXPECT_FALSE(f.lat_deg);
  EXPECT_FALSE(f.lon_deg);
  EXPECT_FALSE(f.alt_msl_m);
  const auto j = to_json(f);
  EXPECT_FALSE(j.contains("lat"));
}

TEST(NmeaDecoder, MissingTrailingFieldsAreTolerated) {
  const auto f = only<GnssFix>(nmea::finish("GPGGA,030719,3747.0873,S,17518.8938,E,6"));
  EXPECT_EQ(f.quality, 6);  // estimated (dead reckoning): a tether-derived fix
  EXPECT_FALSE(f.satellites);
  EXPECT_FALSE(f.hdop);
}

TEST(NmeaDecoder, EveryTalkerIsAccepted) {
  for (std::string talker : {"GP", "GN", "GL", "GA", "GB", "BD", "GQ", "II", "IN"}) {
    const auto f =
        only<GnssFix>(nmea::finish(talker + "GLL,3747.0873,S,17518.8938,E,030719.00,A,A"));
    EXPECT_EQ(f.talker, talker);
    EXPECT_EQ(f.sentence, "GLL");
    EXPECT_TRUE(f.valid);
  }
}

TEST(NmeaDecoder, GllOfNmea15HasNoTimeOrStatus) {
  const auto f = only<GnssFix>(nmea::finish("GPGLL,4916.45,N,12311.12,W"));
  EXPECT_TRUE(f.valid);
  EXPECT_NEAR(*f.lat_deg, 49.274166667, 1e-8);
  EXPECT_NEAR(*f.lon_deg, -123.185333333, 1e-8);
  EXPECT_FALSE(only<GnssFix>(nmea::finish("GPGLL,4916.45,N,12311.12,W,225444,V")).valid);
}

TEST(NmeaDecoder, GgaGetsTheDateOfTheLastRmcOfTheSameDay) {
  nmea::NmeaDecoder d;
  decode(nmea::finish("GPRMC,235959.00,A,4807.038,N,01131.000,E,,,311214,,"), d);
  const auto same =
      decode(nmea::finish("GPGGA,235959.00,4807.038,N,01131.000,E,1,08,1.0,1,M,1,M,,"), d);
  EXPECT_EQ(std::get<GnssFix>(same.records.at(0)).date, (UtcDate{2014, 12, 31}));
  // After midnight, before the next RMC: the date is unknown, not yesterday's.
  const auto next =
      decode(nmea::finish("GPGGA,000000.00,4807.038,N,01131.000,E,1,08,1.0,1,M,1,M,,"), d);
  EXPECT_FALSE(std::get<GnssFix>(next.records.at(0)).date);
  // ZDA gives a date too.
  decode("$GPZDA,160012.71,11,03,2004,-1,00*7D\r\n", d);
  const auto after = decode(nmea::finish("GPGLL,4807.038,N,01131.000,E,160013.00,A"), d);
  EXPECT_EQ(std::get<GnssFix>(after.records.at(0)).date, (UtcDate{2004, 3, 11}));
}

TEST(NmeaDecoder, GsaOfTheBu353S4Log) {
  const auto d = only<GnssDop>("$GPGSA,A,3,17,28,06,01,30,20,26,13,,,,,1.8,1.1,1.5*33\r\n");
  EXPECT_EQ(d.selection, 'A');
  EXPECT_EQ(d.fix_type, 3);
  EXPECT_EQ(d.prns, (std::vector<int>{17, 28, 6, 1, 30, 20, 26, 13}));
  EXPECT_DOUBLE_EQ(*d.pdop, 1.8);
  EXPECT_DOUBLE_EQ(*d.hdop, 1.1);
  EXPECT_DOUBLE_EQ(*d.vdop, 1.5);
  // NMEA 4.11 adds a system ID; it is accepted.
  EXPECT_EQ(
      only<GnssDop>(nmea::finish("GNGSA,A,3,80,71,73,79,69,,,,,,,,1.83,1.09,1.47,2")).prns.size(),
      5u);
}

TEST(NmeaDecoder, GsvWithEmptySnrAndSignalId) {
  const auto g = only<GnssSatellites>(
      nmea::finish("GPGSV,3,1,11,03,03,111,00,04,15,270,00,06,01,010,00,13,06,292,"));
  EXPECT_EQ(g.total_sentences, 3);
  EXPECT_EQ(g.sentence_number, 1);
  EXPECT_EQ(g.in_view, 11);
  ASSERT_EQ(g.satellites.size(), 4u);
  EXPECT_EQ(g.satellites[3].prn, 13);
  EXPECT_EQ(g.satellites[3].azimuth_deg, 292);
  EXPECT_FALSE(g.satellites[3].snr_db);
  // NMEA 4.10: a signal ID after the last group.
  const auto s = only<GnssSatellites>(nmea::finish("GAGSV,1,1,02,02,45,120,38,11,30,200,,7"));
  ASSERT_EQ(s.satellites.size(), 2u);
  EXPECT_EQ(s.satellites[0].snr_db, 38);
}

TEST(NmeaDecoder, VtgInBothForms) {
  const auto v = only<GnssVelocity>(nmea::finish("GPVTG,054.7,T,034.4,M,005.5,N,010.2,K,A"));
  EXPECT_DOUBLE_EQ(*v.course_true_deg, 54.7);
  EXPECT_DOUBLE_EQ(*v.course_mag_deg, 34.4);
  EXPECT_NEAR(*v.speed_mps, 5.5 * 1852.0 / 3600.0, 1e-12);
  EXPECT_EQ(v.mode, 'A');
  const auto old = only<GnssVelocity>(nmea::finish("GPVTG,054.7,034.4,,010.2"));
  EXPECT_DOUBLE_EQ(*old.course_mag_deg, 34.4);
  EXPECT_NEAR(*old.speed_mps, 10.2 / 3.6, 1e-12);  // from km/h when knots are empty
}

TEST(NmeaDecoder, HdtOfTheReference) {
  const auto h = only<GnssHeading>("$GPHDT,274.07,T*03\r\n");
  EXPECT_DOUBLE_EQ(h.true_deg, 274.07);
  EXPECT_EQ(to_json(h)["true_deg"], 274.07);
  // An unsettled gyro sends an empty heading: no record, no error.
  const Decoded empty = decode(nmea::finish("HEHDT,,T"));
  EXPECT_EQ(empty.error, "");
  EXPECT_TRUE(empty.records.empty());
}

TEST(NmeaDecoder, ZdaOfTheReference) {
  const auto z = only<GnssDateTime>("$GPZDA,160012.71,11,03,2004,-1,00*7D\r\n");
  EXPECT_EQ(z.utc->ms, ((16 * 60 + 0) * 60 + 12) * 1000 + 710);
  EXPECT_EQ(z.date, (UtcDate{2004, 3, 11}));
  EXPECT_EQ(z.zone_hours, -1);
  EXPECT_EQ(z.zone_minutes, 0);
}

TEST(NmeaDecoder, GstOfTheReference) {
  const auto e = only<GnssErrorStats>("$GPGST,182141.000,15.5,15.3,7.2,21.8,0.9,0.5,0.8*54\r\n");
  EXPECT_DOUBLE_EQ(*e.rms, 15.5);
  EXPECT_DOUBLE_EQ(*e.semi_major_m, 15.3);
  EXPECT_DOUBLE_EQ(*e.semi_minor_m, 7.2);
  EXPECT_DOUBLE_EQ(*e.orientation_deg, 21.8);
  EXPECT_DOUBLE_EQ(*e.sd_lat_m, 0.9);
  EXPECT_DOUBLE_EQ(*e.sd_lon_m, 0.5);
  EXPECT_DOUBLE_EQ(*e.sd_alt_m, 0.8);
}

TEST(NmeaDecoder, PkcfrOfTheReference) {
  const auto m = only<TetherOffset>("$PKCFR,142305.40,12.37,-4.05,18.62,M*3E\r\n");
  EXPECT_TRUE(m.valid);
  EXPECT_EQ(m.frame, 'M');
  EXPECT_DOUBLE_EQ(m.dn_m, 12.37);
  EXPECT_DOUBLE_EQ(m.de_m, -4.05);
  EXPECT_DOUBLE_EQ(m.dd_m, 18.62);
  EXPECT_EQ(m.utc->ms, ((14 * 60 + 23) * 60 + 5) * 1000 + 400);
  const auto j = to_json(m);
  EXPECT_EQ(j["type"], "tether_offset");
  EXPECT_EQ(j["frame"], "M");
  EXPECT_EQ(j["dn"], 12.37);
  EXPECT_EQ(only<TetherOffset>("$PKCFR,142305.40,12.37,-4.05,18.62,T*27\r\n").frame, 'T');
  const auto none = only<TetherOffset>("$PKCFR,142305.40,,,,T*1F\r\n");
  EXPECT_FALSE(none.valid);
  EXPECT_FALSE(to_json(none).contains("dn"));
  EXPECT_EQ(only<TetherOffset>(nmea::finish("PKCFR,142305.40,1.0,2.0,3.0,B")).frame, 'B');
}

TEST(NmeaDecoder, CockpitSentences) {
  const auto dpt = only<RovTelemetry>(nmea::finish("VRDPT,12.5,0.0"));
  EXPECT_EQ(dpt.source, "cockpit");
  EXPECT_DOUBLE_EQ(*dpt.depth_m, 12.5);
  const auto hdg = only<RovTelemetry>(nmea::finish("VRHDG,350.0,2.0,W,15.0,E"));
  EXPECT_DOUBLE_EQ(*hdg.heading_mag_deg, 348.0);
  EXPECT_DOUBLE_EQ(*hdg.heading_true_deg, 3.0);  // wrapped past north
  const auto bare = only<RovTelemetry>(nmea::finish("VRHDG,90.5,,,,"));
  EXPECT_DOUBLE_EQ(*bare.heading_mag_deg, 90.5);
  EXPECT_FALSE(bare.heading_true_deg);
  EXPECT_DOUBLE_EQ(*only<RovTelemetry>(nmea::finish("VRMTW,14.2,C")).water_temp_c, 14.2);
  EXPECT_NEAR(*only<RovTelemetry>(nmea::finish("VRMTW,50.0,F")).water_temp_c, 10.0, 1e-12);
  const auto nd =
      only<RovTelemetry>(nmea::finish("PVRND,03/11/2024,14:23:05.4,12.3,181.5,-2.5,1.0"));
  EXPECT_DOUBLE_EQ(*nd.depth_m, 12.3);
  EXPECT_DOUBLE_EQ(*nd.heading_mag_deg, 181.5);
  EXPECT_DOUBLE_EQ(*nd.pitch_deg, -2.5);
  EXPECT_DOUBLE_EQ(*nd.roll_deg, 1.0);
  // The documented "p.p.r.r" form.
  const auto joined =
      only<RovTelemetry>(nmea::finish("PVRND,03/11/2024,14:23:05.4,12.3,181.5,-2.5.1.0"));
  EXPECT_DOUBLE_EQ(*joined.pitch_deg, -2.5);
  EXPECT_DOUBLE_EQ(*joined.roll_deg, 1.0);
  // DPT from an echosounder (talker SD) is not the ROV's depth.
  EXPECT_TRUE(decode(nmea::finish("SDDPT,12.5,0.0")).records.empty());
}

TEST(NmeaDecoder, UnsupportedSentencesDecodeToNothing) {
  nmea::NmeaDecoder d;
  for (std::string body : {"GPTXT,01,01,02,ANTSTATUS=OK", "PUBX,00,081350.00,4717.113210,N",
                           "STI,005,1", "AIVDM,1,1,,A,13aEOK?P00PD2wVMdLDRhgvL289?,0"}) {
    const Decoded r = decode(nmea::finish(body), d);
    EXPECT_EQ(r.error, "") << body;
    EXPECT_TRUE(r.records.empty()) << body;
  }
  EXPECT_EQ(d.unsupported(), 4u);
}

TEST(NmeaDecoder, EveryErrorNamesTheFieldAndTheProblem) {
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"GPGGA,030719,3747.0873,S,17518.8938", "GGA: 4 fields, at least 6 expected"},
      {"GPGGA,0307x9,3747.0873,S,17518.8938,E,1",
       "GGA field 1 (UTC time): \"0307x9\" is not hhmmss.ss"},
      {"GPGGA,250719,3747.0873,S,17518.8938,E,1",
       "GGA field 1 (UTC time): \"250719\" is not a time of day"},
      {"GPGGA,0307,3747.0873,S,17518.8938,E,1",
       "GGA field 1 (UTC time): \"0307\" is not hhmmss.ss"},
      {"GPGGA,030719,37x7.0873,S,17518.8938,E,1",
       "GGA field 2 (latitude): \"37x7.0873\" is not ddmm.mmmm"},
      {"GPGGA,030719,3760.0000,S,17518.8938,E,1",
       "GGA field 2 (latitude): \"3760.0000\" has 60 or more minutes"},
      {"GPGGA,030719,9100.0000,S,17518.8938,E,1",
       "GGA field 2 (latitude): \"9100.0000\" is more than 90 degrees"},
      {"GPGGA,030719,3747.0873,,17518.8938,E,1", "GGA field 3 (hemisphere): \"\" is not N or S"},
      {"GPGGA,030719,3747.0873,X,17518.8938,E,1", "GGA field 3 (hemisphere): \"X\" is not N or S"},
      {"GPGGA,030719,3747.0873,S,18118.8938,E,1",
       "GGA field 4 (longitude): \"18118.8938\" is more than 180 degrees"},
      {"GPGGA,030719,3747.0873,S,-7518.8938,E,1",
       "GGA field 4 (longitude): \"-7518.8938\" is not ddmm.mmmm"},
      {"GPGGA,030719,3747.0873,S,17518.8938,N,1", "GGA field 5 (hemisphere): \"N\" is not E or W"},
      {"GPGGA,030719,3747.0873,S,17518.8938,E,x", "GGA field 6 (quality): \"x\" is not an integer"},
      {"GPGGA,030719,3747.0873,S,17518.8938,E,10",
       "GGA field 6 (quality): 10 is out of range (0..9)"},
      {"GPGGA,030719,3747.0873,S,17518.8938,E,1,08,inf",
       "GGA field 8 (HDOP): \"inf\" is not a number"},
      {"GPGGA,030719,3747.0873,S,17518.8938,E,1,08,1e3",
       "GGA field 8 (HDOP): \"1e3\" is not a number"},
      {"GPGGA,030719,3747.0873,S,17518.8938,E,1,08,1.1,59.9,F",
       "GGA field 10 (altitude unit): \"F\" is not one of M"},
      {"GPRMC,030719,X,3747.0873,S,17518.8938,E,0,0,311214",
       "RMC field 2 (status): \"X\" is not one of AV"},
      {"GPRMC,030719,A,3747.0873,S,17518.8938,E,-1,0,311214",
       "RMC field 7 (speed over ground, knots): -1 is out of range (0..100000)"},
      {"GPRMC,030719,A,3747.0873,S,17518.8938,E,0,361,311214",
       "RMC field 8 (course over ground): 361 is out of range (0..360)"},
      {"GPRMC,030719,A,3747.0873,S,17518.8938,E,0,0,321214",
       "RMC field 9 (date): \"321214\" is not a date"},
      {"GPRMC,030719,A,3747.0873,S,17518.8938,E,0,0,3112",
       "RMC field 9 (date): \"3112\" is not ddmmyy"},
      {"GPRMC,030719,A,3747.0873,S,17518.8938,E,0,0,311214,1.0,Q",
       "RMC field 11 (magnetic variation direction): \"Q\" is not one of EW"},
      {"GPRMC,030719,A,3747.0873,S,17518.8938,E,0,0,311214,,,Z",
       "RMC field 12 (FAA mode): \"Z\" is not one of ADEFMNPRS"},
      {"GPGLL,4916.45,N,12311.12", "GLL: 3 fields, at least 4 expected"},
      {"GPGSA,A", "GSA: 1 fields, at least 2 expected"},
      {"GPGSA,A,4", "GSA field 2 (fix type): 4 is out of range (1..3)"},
      {"GPGSA,X,3", "GSA field 1 (selection mode): \"X\" is not one of AM"},
      {"GPGSV,2,3,08", "GSV field 2 (sentence number): 3 of only 2"},
      {"GPGSV,1,1,01,05,91,100,30", "GSV field 5 (elevation): 91 is out of range (-90..90)"},
      {"GPVTG,054.7,X,034.4,M,005.5,N,010.2,K", "VTG field 2 (unit): \"X\" is not one of T"},
      {"GPHDT,361.0,T", "HDT field 1 (heading): 361.0 is out of range (0..360)"},
      {"GPZDA,160012.71,11,13,2004", "ZDA field 3 (month): 13 is out of range (1..12)"},
      {"GPGST,182141.000,-1", "GST field 2 (RMS): -1 is out of range (0..10000000)"},
      {"PKCFR,142305.40,12.37,-4.05,18.62", "PKCFR: 4 fields, 5 expected"},
      {"PKCFR,142305.40,12.37,,18.62,T", "PKCFR: dN, dE and dD must be all present or all empty"},
      {"PKCFR,142305.40,12.37,-4.05,18.62,N", "PKCFR field 5 (frame): \"N\" is not one of TMB"},
      {"PKCFR,142305.40,12.37,-4.05,18.62,", "PKCFR field 5 (frame): empty; T, M or B expected"},
      {"PKCFR,142305.40,12.37,-4.05,18.6x,T", "PKCFR field 4 (dD): \"18.6x\" is not a number"},
      {"PKCFR,142305.40,1000000000000000000000000.00,-4.05,18.62000000000000000000000000000000,T",
       "PKCFR: 94 characters with CR LF, more than 82"},
      {"VRHDG,350.0,2.0,,15.0,E", "HDG field 3 (direction): empty; E or W expected after a value"},
      {"VRMTW,14.2,K", "MTW field 2 (unit): \"K\" is not one of CF"},
      {"PVRND,03/11/2024,14:23:05.4,12.3", "PVRND: 3 fields, 5 or 6 expected"},
      {"PVRND,03/11/2024,14:23:05.4,12.3,181.5,-2.5",
       "PVRND field 5 (pitch.roll): \"-2.5\" is not p.p.r.r"},
      {"gpGGA,1", "address field \"gpGGA\" is not upper-case letters and digits"},
      {"G,1", "address field \"G\" is not 2..10 characters"},
      {"", "address field \"\" is not 2..10 characters"},
  };
  for (const auto& [body, message] : cases) EXPECT_EQ(error_of(body), message) << body;
}

TEST(NmeaDecoder, EncodersRoundTrip) {
  GnssFix fix;
  fix.talker = "GN";
  fix.sentence = "GGA";
  fix.utc = UtcTimeOfDay{((23 * 60 + 59) * 60 + 59) * 1000 + 990};
  fix.lat_deg = -37.7847883333;
  fix.lon_deg = 175.3148966667;
  fix.quality = 2;
  fix.valid = true;
  fix.satellites = 12;
  fix.hdop = 0.87;
  fix.alt_msl_m = -3.2;
  fix.geoid_sep_m = 23.7;
  const auto back = only<GnssFix>(nmea::encode_gga(fix));
  EXPECT_EQ(back.utc, fix.utc);
  EXPECT_NEAR(*back.lat_deg, *fix.lat_deg, 1e-7);  // 5 decimals of minutes: 2 cm
  EXPECT_NEAR(*back.lon_deg, *fix.lon_deg, 1e-7);
  EXPECT_EQ(back.quality, 2);
  EXPECT_EQ(back.satellites, 12);
  EXPECT_DOUBLE_EQ(*back.hdop, 0.87);
  EXPECT_DOUBLE_EQ(*back.alt_msl_m, -3.2);

  fix.sentence = "RMC";
  fix.date = UtcDate{2024, 2, 29};
  fix.speed_mps = 1.5;
  fix.course_deg = 359.5;
  fix.magvar_deg = -12.5;
  fix.mode = 'D';
  const auto rmc = only<GnssFix>(nmea::encode_rmc(fix));
  EXPECT_EQ(rmc.date, fix.date);
  EXPECT_NEAR(*rmc.speed_mps, 1.5, 1e-3);
  EXPECT_DOUBLE_EQ(*rmc.magvar_deg, -12.5);
  EXPECT_EQ(rmc.mode, 'D');
  EXPECT_TRUE(rmc.valid);

  // A coordinate a hair below a whole minute must not print as 60 minutes.
  fix.lat_deg = 10.0 + 59.9999999 / 60.0;
  EXPECT_NEAR(*only<GnssFix>(nmea::encode_gll(fix)).lat_deg, 11.0, 1e-7);

  TetherOffset o;
  o.utc = UtcTimeOfDay{((14 * 60 + 23) * 60 + 5) * 1000 + 400};
  o.valid = true;
  o.dn_m = 12.37;
  o.de_m = -4.05;
  o.dd_m = 18.62;
  o.frame = 'M';
  EXPECT_EQ(nmea::encode_pkcfr(o), "$PKCFR,142305.40,12.37,-4.05,18.62,M*3E\r\n");
  o.valid = false;
  o.frame = 'T';
  EXPECT_EQ(nmea::encode_pkcfr(o), "$PKCFR,142305.40,,,,T*1F\r\n");
  EXPECT_EQ(nmea::encode_hdt(GnssHeading{{}, "GP", 274.07}), "$GPHDT,274.07,T*03\r\n");

  std::vector<GnssSatellite> sats;
  for (int i = 1; i <= 9; ++i)
    sats.push_back({i, i * 5, i * 30, i == 9 ? std::optional<int>() : 40});
  const auto set = nmea::gsv_set("GP", sats);
  ASSERT_EQ(set.size(), 3u);
  const auto third = only<GnssSatellites>(set[2]);
  EXPECT_EQ(third.sentence_number, 3);
  EXPECT_EQ(third.in_view, 9);
  ASSERT_EQ(third.satellites.size(), 1u);
  EXPECT_EQ(third.satellites[0].prn, 9);
  EXPECT_FALSE(third.satellites[0].snr_db);

  GnssDop dop;
  dop.talker = "GP";
  dop.fix_type = 3;
  dop.prns = {1, 2, 3};
  dop.pdop = 1.5;
  dop.hdop = 0.9;
  dop.vdop = 1.2;
  const auto d = only<GnssDop>(nmea::encode_gsa(dop));
  EXPECT_EQ(d.prns, dop.prns);
  EXPECT_DOUBLE_EQ(*d.vdop, 1.2);

  GnssVelocity v;
  v.talker = "GP";
  v.course_true_deg = 10.0;
  v.speed_mps = 2.0;
  v.mode = 'A';
  EXPECT_NEAR(*only<GnssVelocity>(nmea::encode_vtg(v)).speed_mps, 2.0, 1e-3);

  GnssDateTime z;
  z.talker = "GP";
  z.utc = UtcTimeOfDay{1000};
  z.date = UtcDate{2004, 3, 11};
  z.zone_hours = -1;
  z.zone_minutes = 0;
  EXPECT_EQ(only<GnssDateTime>(nmea::encode_zda(z)).date, z.date);

  GnssErrorStats e;
  e.talker = "GP";
  e.utc = UtcTimeOfDay{1000};
  e.rms = 15.5;
  e.sd_alt_m = 0.8;
  const auto gst = only<GnssErrorStats>(nmea::encode_gst(e));
  EXPECT_DOUBLE_EQ(*gst.rms, 15.5);
  EXPECT_FALSE(gst.semi_major_m);
}
