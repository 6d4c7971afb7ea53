// The head's mounting geometry (mapping/head_geometry.hpp), the one module every road uses,
// against directions worked out by hand.
#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <utility>

#include "cavemap/mapping/head_geometry.hpp"
#include "cavemap/mapping/pose/angles.hpp"

using namespace cavemap;
using namespace cavemap::mapping;
using mapping::pose::deg_to_rad;
using protocol::SonarMounting;
using protocol::SonarOrientation;

namespace {

constexpr double kTol = 1e-12;
const Vec3 kEast{1, 0, 0}, kWest{-1, 0, 0}, kNorth{0, 1, 0}, kSouth{0, -1, 0}, kUp{0, 0, 1},
    kDown{0, 0, -1};

BodyPose facing(double heading_deg, double pitch_deg = 0.0, double roll_deg = 0.0) {
  BodyPose s;
  s.position = {10.0, 20.0, -5.0};
  s.heading_deg = heading_deg;
  s.pitch_deg = pitch_deg;
  s.roll_deg = roll_deg;
  return s;
}

SonarMounting mounting(SonarOrientation o, bool inverted = false) {
  SonarMounting m;
  m.orientation = o;
  m.inverted = inverted;
  return m;
}

void expect_vec(Vec3 got, Vec3 want, const char* what) {
  EXPECT_NEAR(got.x, want.x, kTol) << what;
  EXPECT_NEAR(got.y, want.y, kTol) << what;
  EXPECT_NEAR(got.z, want.z, kTol) << what;
}

void expect_beam(const BodyPose& s, const SonarMounting& m, std::uint16_t bearing, Vec3 direction,
                 Vec3 normal, const char* what) {
  const Beam g = beam_of(s, m, bearing);
  expect_vec(g.direction, direction, what);
  expect_vec(g.plane_normal, normal, what);
  EXPECT_NEAR(norm(g.direction), 1.0, kTol);
  EXPECT_NEAR(dot(g.direction, g.plane_normal), 0.0, kTol) << "the beam lies in its scan plane";
}

}  // namespace

TEST(HeadGeometry, HorizontalUprightFacingEast) {
  const BodyPose s = facing(90.0);
  const SonarMounting m = mounting(SonarOrientation::horizontal);
  // Ahead is the ROV's bow (east); right 90° is starboard, which faces south; the scan plane's
  // axis (forward x starboard) is down.
  expect_beam(s, m, 3200, kEast, kDown, "3200 ahead");
  expect_beam(s, m, 4800, kSouth, kDown, "4800 right");
  expect_beam(s, m, 1600, kNorth, kDown, "1600 left");
  expect_beam(s, m, 0, kWest, kDown, "0 astern");
  // docs/protocols/seanet.md's example, 4622 = +79.9875°: cos along the bow, sin to starboard.
  expect_beam(s, m, 4622, {std::cos(deg_to_rad(79.9875)), -std::sin(deg_to_rad(79.9875)), 0}, kDown,
              "4622");
  EXPECT_EQ(beam_of(s, m, 3200).origin, s.position);
}

TEST(HeadGeometry, HorizontalFacingNorthAndInverted) {
  const BodyPose s = facing(0.0);
  expect_beam(s, mounting(SonarOrientation::horizontal), 4800, kEast, kDown, "upright right");
  // Upside down the bearings run the other way: 4800 is to port.
  const SonarMounting inv = mounting(SonarOrientation::horizontal, true);
  expect_beam(s, inv, 4800, kWest, kUp, "inverted 4800");
  expect_beam(s, inv, 3200, kNorth, kUp, "inverted ahead is still ahead");
  expect_beam(s, inv, 0, kSouth, kUp, "inverted astern is still astern");
}

TEST(HeadGeometry, VerticalAthwartshipsGivesCrossSections) {
  // The ROV faces east along a tunnel; the head sweeps the plane across it: up, starboard
  // (south), down, port (north). The plane's axis is the bow.
  const BodyPose s = facing(90.0);
  const SonarMounting m = mounting(SonarOrientation::vertical_athwartships);
  expect_beam(s, m, 3200, kUp, kEast, "3200 up");
  expect_beam(s, m, 4800, kSouth, kEast, "4800 starboard");
  expect_beam(s, m, 0, kDown, kEast, "0 down");
  expect_beam(s, m, 1600, kNorth, kEast, "1600 port");
  const double c = std::cos(deg_to_rad(45)), sn = std::sin(deg_to_rad(45));
  expect_beam(s, m, 4000, {0, -sn, c}, kEast, "4000: up and to starboard");
  const SonarMounting inv = mounting(SonarOrientation::vertical_athwartships, true);
  expect_beam(s, inv, 4800, kNorth, kWest, "inverted 4800 to port");
}

TEST(HeadGeometry, VerticalForeAftScansAlongTheRov) {
  const BodyPose s = facing(90.0);
  const SonarMounting m = mounting(SonarOrientation::vertical_fore_aft);
  expect_beam(s, m, 3200, kUp, kNorth, "3200 up");
  expect_beam(s, m, 4800, kEast, kNorth, "4800 forward");
  expect_beam(s, m, 1600, kWest, kNorth, "1600 aft");
  expect_beam(s, m, 0, kDown, kNorth, "0 down");
}

TEST(HeadGeometry, OffsetsTurnWithTheRovAndBearingOffsetAddsClockwise) {
  SonarMounting m = mounting(SonarOrientation::horizontal);
  m.offset_forward_m = 0.5;
  m.offset_starboard_m = 0.2;
  m.offset_down_m = 0.3;
  const Beam east = beam_of(facing(90.0), m, 3200);
  EXPECT_NEAR(east.origin.x, 10.5, kTol);  // forward is east
  EXPECT_NEAR(east.origin.y, 19.8, kTol);  // starboard is south
  EXPECT_NEAR(east.origin.z, -5.3, kTol);  // down is down
  const Beam north = beam_of(facing(0.0), m, 3200);
  EXPECT_NEAR(north.origin.x, 10.2, kTol);
  EXPECT_NEAR(north.origin.y, 20.5, kTol);

  m.bearing_offset_deg = 10.0;
  expect_beam(facing(0.0), m, 3200, {std::sin(deg_to_rad(10)), std::cos(deg_to_rad(10)), 0}, kDown,
              "ahead plus 10° clockwise");
  m.inverted = true;  // the offset is in the ROV's sense, after the inversion
  expect_beam(facing(0.0), m, 3200, {std::sin(deg_to_rad(10)), std::cos(deg_to_rad(10)), 0}, kUp,
              "inverted ahead plus 10°");
}

TEST(HeadGeometry, PitchAndRollTiltTheScanPlane) {
  // Nose up 90°: the bow points up, a horizontal head's ahead beam with it, and the belly
  // (the plane's axis) faces where the bow was.
  expect_beam(facing(0.0, 90.0), mounting(SonarOrientation::horizontal), 3200, kUp, kNorth,
              "pitched up");
  // Starboard down 90°: starboard points down.
  expect_beam(facing(0.0, 0.0, 90.0), mounting(SonarOrientation::vertical_athwartships), 4800,
              kDown, kNorth, "rolled");
  // A small pitch, worked out: 5° nose up facing east, ahead beam = (cos 5, 0, sin 5).
  expect_beam(facing(90.0, 5.0), mounting(SonarOrientation::horizontal), 3200,
              {std::cos(deg_to_rad(5)), 0, std::sin(deg_to_rad(5))},
              {std::sin(deg_to_rad(5)), 0, -std::cos(deg_to_rad(5))}, "5° pitch");
}

TEST(HeadGeometry, BodyToLocalIsARotation) {
  for (double h : {0.0, 37.0, 181.0, 359.0}) {
    for (double p : {-10.0, 0.0, 15.0}) {
      for (double r : {-20.0, 0.0, 5.0}) {
        const Vec3 a = body_to_local({1, 0, 0}, h, p, r);
        const Vec3 b = body_to_local({0, 1, 0}, h, p, r);
        const Vec3 c = body_to_local({0, 0, 1}, h, p, r);
        EXPECT_NEAR(norm(a), 1.0, kTol);
        EXPECT_NEAR(dot(a, b), 0.0, kTol);
        // forward x starboard = down, in any attitude (a proper rotation).
        const Vec3 ab = cross(a, b);
        EXPECT_NEAR(ab.x, c.x, kTol);
        EXPECT_NEAR(ab.y, c.y, kTol);
        EXPECT_NEAR(ab.z, c.z, kTol);
      }
    }
  }
}

// Every mounting × inverted × bearing offset × attitude, with the expected beam written out from
// the conventions (head_geometry.hpp) rather than computed by the module: facing north, the ROV's
// forward F, starboard S = east and up U are
//   level:         F = north,                 U = up
//   nose up 10°:   F = (0, cos 10, sin 10),   U = (0, −sin 10, cos 10)
// and the head's ahead/right axes are (F, S), (U, S), (U, F) for the three mountings. A bearing
// at φ from ahead points at angle θ = φ + offset (upright) or θ = offset − φ (inverted) from
// ahead towards the vehicle's right: cos θ · ahead + sin θ · right.
TEST(HeadGeometry, EveryMountingInvertedOffsetAndTiltByHand) {
  const struct {
    SonarOrientation orientation;
    const char* name;
  } mountings[] = {{SonarOrientation::horizontal, "horizontal"},
                   {SonarOrientation::vertical_athwartships, "athwartships"},
                   {SonarOrientation::vertical_fore_aft, "fore-aft"}};
  for (const double pitch : {0.0, 10.0}) {
    const double cp = std::cos(deg_to_rad(pitch)), sp = std::sin(deg_to_rad(pitch));
    const Vec3 F{0.0, cp, sp}, S{1.0, 0.0, 0.0}, U{0.0, -sp, cp};
    for (const auto& mt : mountings) {
      const Vec3 ahead = mt.orientation == SonarOrientation::horizontal ? F : U;
      const Vec3 right = mt.orientation == SonarOrientation::vertical_fore_aft ? F : S;
      for (const bool inverted : {false, true}) {
        for (const double offset : {0.0, 30.0}) {
          SonarMounting m = mounting(mt.orientation, inverted);
          m.bearing_offset_deg = offset;
          // 3200 ahead, 4000 = +45°, 4800 = +90°, 1600 = −90°, 0 = astern.
          for (const auto& [bearing, phi] :
               {std::pair{3200, 0.0}, {4000, 45.0}, {4800, 90.0}, {1600, -90.0}, {0, -180.0}}) {
            const double theta = deg_to_rad(inverted ? offset - phi : phi + offset);
            const Vec3 want = ahead * std::cos(theta) + right * std::sin(theta);
            const Vec3 normal = cross(ahead, right) * (inverted ? -1.0 : 1.0);
            const std::string what = std::string(mt.name) + (inverted ? " inverted" : " upright") +
                                     " offset " + std::to_string(offset) + " pitch " +
                                     std::to_string(pitch) + " bearing " + std::to_string(bearing);
            expect_beam(facing(0.0, pitch), m, static_cast<std::uint16_t>(bearing), want, normal,
                        what.c_str());
          }
        }
      }
    }
  }
}

TEST(HeadGeometry, TheOffsetIsTheVehiclesNotTheHeads) {
  // An inverted horizontal head turned 30° to starboard on its mount: its "ahead" points 30°
  // to starboard of the bow, and its bearings then run anticlockwise from there.
  SonarMounting m = mounting(SonarOrientation::horizontal, true);
  m.bearing_offset_deg = 30.0;
  const auto at = [&](double deg) {
    return Vec3{std::sin(deg_to_rad(deg)), std::cos(deg_to_rad(deg)), 0.0};
  };
  expect_beam(facing(0.0), m, 3200, at(30.0), kUp, "ahead: 30° to starboard");
  expect_beam(facing(0.0), m, 4800, at(30.0 - 90.0), kUp, "bearing +90°: 60° to port");
}
