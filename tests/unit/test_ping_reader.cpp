// The ping reader (ping_reader.hpp): the echo detector's reading and the slope across the beam of
// the wall the return came from, measured against the previous ping of the scan.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

#include "cavemap/mapping/ping_reader.hpp"

namespace cavemap::mapping::reader_test {
namespace {

constexpr double kDeg = 3.14159265358979323846 / 180.0;
constexpr double kBin = 0.02;
const Vec3 kHead{1.0, 2.0, -5.0};

// A flat vertical wall met at 60° incidence by bearing 0 at 10 m, its normal turned towards −y:
// at bearing β (towards +y) it lies at 10 · cos 60° / cos(β − 60°).
double wall_range(double bearing) {
  constexpr double incidence = 60.0 * kDeg;
  return 10.0 * std::cos(incidence) / std::cos(bearing - incidence);
}

// A ping at `bearing` in the horizontal scan plane with its echo centred at `range`: three bins
// of 150 counts over a background of 20, so the centre of power is the middle bin's centre.
PlacedRay ping(double bearing, double range, std::int64_t time_ns) {
  PlacedRay r;
  r.time_ns = time_ns;
  r.origin = kHead;
  r.direction = {std::cos(bearing), std::sin(bearing), 0.0};
  r.plane_normal = {0.0, 0.0, 1.0};
  r.bin_length_m = kBin;
  r.intensities.assign(1500, 20);
  const auto middle = static_cast<std::size_t>(std::lround(range / kBin - 0.5));
  for (std::size_t i = middle - 1; i <= middle + 1; ++i) r.intensities[i] = 150;
  return r;
}

PingReader reader() {
  EchoDetectorParams d;
  d.adaptive = false;  // the configured threshold from the first ping
  return PingReader(d, WallSlopeParams{});
}

constexpr std::int64_t kT0 = 1'000'000'000;
constexpr std::int64_t kStep = 78'000'000;  // a ping every 78 ms

TEST(PingReader, TheSlopeIsTheLineThroughThisReturnAndThePreviousOne) {
  PingReader r = reader();
  const PingReading first = r.read(ping(-1.8 * kDeg, wall_range(-1.8 * kDeg), kT0));
  ASSERT_TRUE(first.first);
  EXPECT_EQ(first.wall_slope, 0.0) << "nothing before it";
  const PingReading second = r.read(ping(0.0, wall_range(0.0), kT0 + kStep));
  ASSERT_TRUE(second.first);
  // The secant between the two bearings: (10 − 10.58 m) / 1.8°, −18.5 m a radian, to within
  // the centres' rounding to a bin (±0.01 m each: ±0.6 m a radian).
  const double secant = (wall_range(0.0) - wall_range(-1.8 * kDeg)) / (1.8 * kDeg);
  EXPECT_NEAR(second.wall_slope, secant, 0.7);
  EXPECT_LT(second.wall_slope, -17.0);
  // Turning the other way round the scan, the angle changes sign and so does the range change:
  // the slope is the same wall's.
  PingReader back = reader();
  back.read(ping(1.8 * kDeg, wall_range(1.8 * kDeg), kT0));
  const PingReading other = back.read(ping(0.0, wall_range(0.0), kT0 + kStep));
  const double other_secant = (wall_range(1.8 * kDeg) - wall_range(0.0)) / (1.8 * kDeg);
  EXPECT_NEAR(other.wall_slope, other_secant, 0.7);
  EXPECT_LT(other.wall_slope, -14.0);
}

TEST(PingReader, NoSlopeAcrossScansGapsStepsOrPingsWithoutAReturn) {
  const auto slope_after = [](const PlacedRay& before) {
    PingReader r = reader();
    r.read(before);
    return r.read(ping(0.0, wall_range(0.0), kT0 + kStep)).wall_slope;
  };
  const PlacedRay good = ping(-1.8 * kDeg, wall_range(-1.8 * kDeg), kT0);
  EXPECT_NE(slope_after(good), 0.0);
  PlacedRay tilted = good;
  tilted.plane_normal = {0.0, std::sin(10.0 * kDeg), std::cos(10.0 * kDeg)};
  EXPECT_EQ(slope_after(tilted), 0.0) << "another scan plane";
  PlacedRay raised = good;
  raised.origin.z += 0.5;
  EXPECT_EQ(slope_after(raised), 0.0) << "its return 0.5 m off this scan plane";
  PlacedRay early = good;
  early.time_ns = kT0 + kStep - 1'500'000'000;
  EXPECT_EQ(slope_after(early), 0.0) << "1.5 s before";
  PlacedRay later = good;
  later.time_ns = kT0 + kStep;
  EXPECT_EQ(slope_after(later), 0.0) << "no time between them";
  EXPECT_EQ(slope_after(ping(-0.1 * kDeg, wall_range(-0.1 * kDeg), kT0)), 0.0) << "same bearing";
  EXPECT_EQ(slope_after(ping(-6.0 * kDeg, wall_range(-6.0 * kDeg), kT0)), 0.0) << "too far round";
  // A step in range (a rock 5 m nearer 1.8° round) is two surfaces: steeper than a wall at 75°.
  EXPECT_EQ(slope_after(ping(-1.8 * kDeg, 5.0, kT0)), 0.0) << "a step in range";
  PlacedRay blank = good;
  blank.intensities.assign(1500, 20);
  EXPECT_EQ(slope_after(blank), 0.0) << "the ping before had no return";
  // A ping without a return in between: the one before it is two steps back and not used.
  PingReader r = reader();
  r.read(good);
  r.read(blank);
  EXPECT_EQ(r.read(ping(0.0, wall_range(0.0), kT0 + 2 * kStep)).wall_slope, 0.0);
  // Switched off.
  EchoDetectorParams d;
  d.adaptive = false;
  PingReader off(d, WallSlopeParams{0.0, 1.0});
  off.read(good);
  EXPECT_EQ(off.read(ping(0.0, wall_range(0.0), kT0 + kStep)).wall_slope, 0.0);
}

TEST(PingReader, UsableSlopesAreFiniteAndNoSteeperThanTheLargestIncidence) {
  // At 10 m, a wall at 75° slopes 10 · tan 75° = 37.3 m a radian.
  EXPECT_EQ(usable_wall_slope(-18.5, 10.0, 75.0), -18.5);
  EXPECT_EQ(usable_wall_slope(37.0, 10.0, 75.0), 37.0);
  EXPECT_EQ(usable_wall_slope(38.0, 10.0, 75.0), 0.0);
  EXPECT_EQ(usable_wall_slope(-38.0, 10.0, 75.0), 0.0);
  EXPECT_EQ(usable_wall_slope(5.0, 10.0, 0.0), 0.0) << "off";
  EXPECT_EQ(usable_wall_slope(5.0, 0.0, 75.0), 0.0) << "no range";
  EXPECT_EQ(usable_wall_slope(std::numeric_limits<double>::quiet_NaN(), 10.0, 75.0), 0.0);
  EXPECT_EQ(usable_wall_slope(std::numeric_limits<double>::infinity(), 10.0, 75.0), 0.0);
}

TEST(PingReader, BadSettingsAreRefusedNamingThem) {
  EXPECT_EQ(validate(WallSlopeParams{}), "");
  EXPECT_NE(validate(WallSlopeParams{90.0, 1.0}).find("max_incidence_deg"), std::string::npos);
  EXPECT_NE(validate(WallSlopeParams{-1.0, 1.0}).find("max_incidence_deg"), std::string::npos);
  EXPECT_NE(validate(WallSlopeParams{75.0, -1.0}).find("max_gap_s"), std::string::npos);
  EXPECT_NE(
      validate(WallSlopeParams{75.0, std::numeric_limits<double>::quiet_NaN()}).find("max_gap_s"),
      std::string::npos);
  EXPECT_THROW(PingReader({}, WallSlopeParams{90.0, 1.0}), std::invalid_argument);
}

TEST(PingReader, TheSamePingsGiveTheSameReadings) {
  PingReader a = reader(), b = reader();
  for (int i = 0; i < 8; ++i) {
    const double bearing = (i * 1.8 - 7.2) * kDeg;
    const PlacedRay p = ping(bearing, wall_range(bearing), kT0 + i * kStep);
    EXPECT_EQ(a.read(p), b.read(p)) << i;
  }
}

}  // namespace
}  // namespace cavemap::mapping::reader_test
