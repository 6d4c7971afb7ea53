#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "cavemap/protocol/record_json.hpp"

using namespace cavemap::protocol;

TEST(RecordJson, EveryRecordHasAType) {
  const Record records[] = {SonarAlive{},   SonarVersion{},   SonarBBUser{},  SonarAux{},
                            SonarOther{},   SonarPing{},      RovTelemetry{}, GnssFix{},
                            GnssHeading{},  GnssSatellites{}, GnssDop{},      GnssVelocity{},
                            GnssDateTime{}, GnssErrorStats{}, TetherOffset{}, DeviceEvent{}};
  for (const Record& r : records) {
    const auto j = to_json(r);
    ASSERT_TRUE(j.contains("type"));
    EXPECT_EQ(j["type"], record_type_name(r));
  }
}

TEST(RecordJson, FixFollowsTheDesignContract) {
  GnssFix f;
  f.sentence = "GGA";
  f.talker = "GP";
  f.utc = UtcTimeOfDay{3 * 3'600'000 + 7 * 60'000 + 19'000};
  f.lat_deg = -37.784788333;
  f.lon_deg = 175.314896667;
  f.quality = 1;
  f.satellites = 8;
  f.hdop = 1.1;
  f.alt_msl_m = 59.9;
  const auto j = to_json(f);
  EXPECT_EQ(j["type"], "fix");
  EXPECT_EQ(j["time"], "03:07:19.000");
  EXPECT_EQ(j["sats"], 8);
  EXPECT_DOUBLE_EQ(j["alt_msl"].get<double>(), 59.9);
  EXPECT_FALSE(j.contains("speed_mps"));  // absent stays absent, never 0
}

TEST(RecordJson, HeadDataCarriesBearingInBothUnits) {
  SonarPing p;
  p.bearing = 4622;
  p.intensities = {17, 0, 27};
  p.bin_length_m = 0.0638;
  const auto j = to_json(p);
  EXPECT_EQ(j["type"], "head_data");
  EXPECT_EQ(j["bearing"], 4622);
  EXPECT_NEAR(j["bearing_deg"].get<double>(), 259.9875, 1e-9);
  EXPECT_EQ(j["nbins"], 3);
  EXPECT_EQ(j["intensities"], nlohmann::json::array({17, 0, 27}));
}

TEST(RecordJson, TetherOffsetWithoutSolutionHasNoOffsets) {
  TetherOffset t;
  t.valid = false;
  const auto j = to_json(t);
  EXPECT_FALSE(j.contains("dn"));
  EXPECT_EQ(j["frame"], "T");
}
