// The /map/rays codec: what `cavemap map` rebuilds the live map from.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <limits>

#include "cavemap/mapping/placed_ray_codec.hpp"

namespace cavemap::mapping {
namespace {

PlacedRay sample_ray() {
  PlacedRay r;
  r.time_ns = 1'765'000'000'123'456'789;
  r.origin = {12.5, -3.25, -4.0};
  r.direction = {0.6, 0.8, 0.0};
  r.plane_normal = {0.0, 0.0, 1.0};
  r.bin_length_m = 0.0501;
  r.sigma_m = 1.75;
  r.water_surface_z = 0.25;
  for (int i = 0; i < 300; ++i) r.intensities.push_back(static_cast<std::uint8_t>(i * 13));
  return r;
}

void expect_same(const PlacedRay& a, const PlacedRay& b) {
  EXPECT_EQ(a.time_ns, b.time_ns);
  EXPECT_EQ(a.origin, b.origin);
  EXPECT_EQ(a.direction, b.direction);
  EXPECT_EQ(a.plane_normal, b.plane_normal);
  EXPECT_EQ(a.bin_length_m, b.bin_length_m);  // exact: doubles travel as their bits
  EXPECT_EQ(a.sigma_m, b.sigma_m);
  EXPECT_EQ(a.reading, b.reading);
  if (std::isnan(a.water_surface_z)) {
    EXPECT_TRUE(std::isnan(b.water_surface_z));
  } else {
    EXPECT_EQ(a.water_surface_z, b.water_surface_z);
  }
  EXPECT_EQ(a.intensities, b.intensities);
}

std::string ray_codec_error_of(const std::vector<std::uint8_t>& bytes) {
  const auto r = decode_placed_ray(bytes);
  EXPECT_FALSE(r.has_value());
  return r ? std::string() : r.error();
}

void put_double(std::vector<std::uint8_t>& b, std::size_t at, double v) {
  std::memcpy(b.data() + at, &v, sizeof v);
}

TEST(PlacedRayCodec, RoundTripsExactly) {
  const PlacedRay r = sample_ray();
  const auto bytes = encode_placed_ray(r);
  ASSERT_EQ(bytes.size(), kPlacedRayHeaderBytes + 300);
  const auto back = decode_placed_ray(bytes);
  ASSERT_TRUE(back) << back.error();
  expect_same(r, *back);
  EXPECT_EQ(encode_placed_ray(*back), bytes);
}

TEST(PlacedRayCodec, LayoutIsTheDocumentedOne) {
  const auto b = encode_placed_ray(sample_ray());
  EXPECT_EQ(b[0], 4);  // version
  EXPECT_EQ(b[1], 0);
  EXPECT_EQ(b[2] | b[3] << 8, 300);
  std::int64_t t = 0;
  std::memcpy(&t, b.data() + 4, 8);
  EXPECT_EQ(t, 1'765'000'000'123'456'789);
  double x = 0, bin = 0, sigma = 0, surface = 0;
  std::memcpy(&x, b.data() + 12, 8);
  std::memcpy(&bin, b.data() + 84, 8);
  std::memcpy(&sigma, b.data() + 92, 8);
  std::memcpy(&surface, b.data() + 100, 8);
  EXPECT_EQ(x, 12.5);
  EXPECT_EQ(bin, 0.0501);
  EXPECT_EQ(sigma, 1.75);
  EXPECT_EQ(surface, 0.25);
  EXPECT_EQ(b[108], 0);  // no reading
  EXPECT_EQ(b[152], 0);
  EXPECT_EQ(b[153], 13);
}

TEST(PlacedRayCodec, TheEchoReadingTravelsWithTheRay) {
  for (const bool learning : {false, true}) {
    PlacedRay r = sample_ray();
    PingReading reading;
    reading.near_field_bins = 26;
    reading.learning = learning;
    EchoReturn e;
    e.first_bin = 97;
    e.peak_bin = 99;
    e.last_bin = 103;
    e.centroid_bin = 99.83;
    e.peak = 142;
    reading.first = e;
    r.reading = reading;
    const auto bytes = encode_placed_ray(r);
    EXPECT_EQ(bytes[108], learning ? 0x0B : 0x09);
    const auto back = decode_placed_ray(bytes);
    ASSERT_TRUE(back) << back.error();
    expect_same(r, *back);
    // A reading that cannot belong to this ping is refused, naming it.
    auto bad = bytes;
    bad[116] = 0x2C;  // last bin 300: beyond the ping
    bad[117] = 0x01;
    EXPECT_NE(ray_codec_error_of(bad).find("a first return at bins"), std::string::npos);
    bad = bytes;
    bad[108] = 0x20;
    EXPECT_NE(ray_codec_error_of(bad).find("reading flags"), std::string::npos);
  }
  // A second return, after the first.
  PlacedRay two = sample_ray();
  two.reading = PingReading{};
  two.reading->near_field_bins = 26;
  two.reading->first = EchoReturn{40, 41, 40.9, 43, 120};
  two.reading->second = EchoReturn{150, 152, 152.2, 155, 97};
  const auto bytes = encode_placed_ray(two);
  EXPECT_EQ(bytes[108], 0x19);
  EXPECT_EQ(bytes[128], 97);
  EXPECT_EQ(bytes[130] | bytes[131] << 8, 150);
  EXPECT_EQ(bytes[132] | bytes[133] << 8, 152);
  EXPECT_EQ(bytes[134] | bytes[135] << 8, 155);
  double centre = 0;
  std::memcpy(&centre, bytes.data() + 136, 8);
  EXPECT_EQ(centre, 152.2);
  const auto back2 = decode_placed_ray(bytes);
  ASSERT_TRUE(back2) << back2.error();
  expect_same(two, *back2);
  // The second return must lie after the first, inside the ping; it needs a first.
  auto bad = bytes;
  bad[130] = 42;  // first bin 42: inside the first return
  bad[131] = 0;
  EXPECT_NE(ray_codec_error_of(bad).find("a second return at bins"), std::string::npos);
  bad = bytes;
  bad[108] = 0x11;  // a second return without a first
  EXPECT_NE(ray_codec_error_of(bad).find("reading flags"), std::string::npos);
  bad = bytes;
  bad[108] = 0x09;  // the second return's fields without its flag
  EXPECT_NE(ray_codec_error_of(bad).find("without a second return"), std::string::npos);
  bad = bytes;
  bad[129] = 1;
  EXPECT_NE(ray_codec_error_of(bad).find("reserved reading bytes"), std::string::npos);

  // The wall's slope at the first return; finite, and zero without a return.
  PlacedRay sloped = two;
  sloped.reading->wall_slope = -18.25;
  const auto sloped_bytes = encode_placed_ray(sloped);
  double slope = 0;
  std::memcpy(&slope, sloped_bytes.data() + 144, 8);
  EXPECT_EQ(slope, -18.25);
  const auto back_sloped = decode_placed_ray(sloped_bytes);
  ASSERT_TRUE(back_sloped) << back_sloped.error();
  expect_same(sloped, *back_sloped);
  bad = sloped_bytes;
  put_double(bad, 144, std::numeric_limits<double>::infinity());
  EXPECT_NE(ray_codec_error_of(bad).find("wall slope"), std::string::npos);
  PlacedRay no_return = sample_ray();
  no_return.reading = PingReading{};
  no_return.reading->wall_slope = 3.0;  // without a return there is no slope to keep
  bad = encode_placed_ray(no_return);
  std::memcpy(&slope, bad.data() + 144, 8);
  EXPECT_EQ(slope, 0.0);
  put_double(bad, 144, 3.0);
  EXPECT_NE(ray_codec_error_of(bad).find("without a return"), std::string::npos);

  PlacedRay blocked = sample_ray();
  blocked.reading = PingReading{};
  blocked.reading->blocked_in_near_field = true;
  blocked.reading->near_field_bins = 40;
  const auto back = decode_placed_ray(encode_placed_ray(blocked));
  ASSERT_TRUE(back) << back.error();
  expect_same(blocked, *back);
}

TEST(PlacedRayCodec, AnUnknownSurfaceTravelsAsNaN) {
  PlacedRay r = sample_ray();
  r.water_surface_z = std::numeric_limits<double>::quiet_NaN();
  const auto back = decode_placed_ray(encode_placed_ray(r));
  ASSERT_TRUE(back) << back.error();
  expect_same(r, *back);
}

TEST(PlacedRayCodec, VersionThreeRaysStillDecodeWithoutASlope) {
  // A version 3 ray is version 4 without bytes 144..151.
  PlacedRay r = sample_ray();
  r.reading = PingReading{};
  r.reading->first = EchoReturn{40, 41, 40.9, 43, 120};
  r.reading->second = EchoReturn{150, 152, 152.2, 155, 97};
  r.reading->wall_slope = 7.5;
  auto b = encode_placed_ray(r);
  b.erase(b.begin() + 144, b.begin() + 152);
  b[0] = 3;
  const auto back = decode_placed_ray(b);
  ASSERT_TRUE(back) << back.error();
  r.reading->wall_slope = 0.0;
  expect_same(r, *back);
}

TEST(PlacedRayCodec, VersionTwoRaysStillDecode) {
  // A version 2 ray is version 4 without bytes 128..151: one return at most, no slope.
  PlacedRay r = sample_ray();
  r.reading = PingReading{};
  r.reading->first = EchoReturn{40, 41, 40.9, 43, 120};
  auto b = encode_placed_ray(r);
  b.erase(b.begin() + 128, b.begin() + 152);
  b[0] = 2;
  const auto back = decode_placed_ray(b);
  ASSERT_TRUE(back) << back.error();
  expect_same(r, *back);
  b[108] = 0x19;  // version 2 knows no second return
  EXPECT_NE(ray_codec_error_of(b).find("reading flags"), std::string::npos);
}

TEST(PlacedRayCodec, VersionOneRaysStillDecodeWithTheSurfaceAtZero) {
  // A version 1 ray is version 4 without bytes 100..151; only the pose estimator wrote them, in
  // a frame whose z = 0 is the sea surface.
  auto b = encode_placed_ray(sample_ray());
  b.erase(b.begin() + 100, b.begin() + 152);
  b[0] = 1;
  const auto back = decode_placed_ray(b);
  ASSERT_TRUE(back) << back.error();
  PlacedRay want = sample_ray();
  want.water_surface_z = 0.0;
  expect_same(want, *back);
  EXPECT_NE(ray_codec_error_of(std::vector<std::uint8_t>(b.begin(), b.end() - 1))
                .find("bytes for 300 bins"),
            std::string::npos);
}

TEST(PlacedRayCodec, EveryTruncationIsRefused) {
  const auto b = encode_placed_ray(sample_ray());
  for (std::size_t n = 0; n < b.size(); ++n) {
    const std::vector<std::uint8_t> cut(b.begin(), b.begin() + static_cast<std::ptrdiff_t>(n));
    EXPECT_FALSE(decode_placed_ray(cut)) << n;
  }
  EXPECT_NE(ray_codec_error_of({2, 0, 1}).find("shorter than the 100-byte header"),
            std::string::npos);
  std::vector<std::uint8_t> v2_short(104, 0);
  v2_short[0] = 2;
  EXPECT_NE(ray_codec_error_of(v2_short).find("shorter than the 128-byte header"),
            std::string::npos);
  std::vector<std::uint8_t> v3_short(130, 0);
  v3_short[0] = 3;
  EXPECT_NE(ray_codec_error_of(v3_short).find("shorter than the 144-byte header"),
            std::string::npos);
  std::vector<std::uint8_t> v4_short(148, 0);
  v4_short[0] = 4;
  EXPECT_NE(ray_codec_error_of(v4_short).find("shorter than the 152-byte header"),
            std::string::npos);
  auto longer = b;
  longer.push_back(7);
  EXPECT_NE(ray_codec_error_of(longer).find("bytes for 300 bins"), std::string::npos);
}

TEST(PlacedRayCodec, EveryFieldCheckNamesTheField) {
  const auto good = encode_placed_ray(sample_ray());
  auto b = good;
  b[0] = 5;
  EXPECT_NE(ray_codec_error_of(b).find("format version 5"), std::string::npos);
  b[0] = 0;
  EXPECT_NE(ray_codec_error_of(b).find("format version 0"), std::string::npos);
  b = good;
  b[1] = 9;
  EXPECT_NE(ray_codec_error_of(b).find("reserved byte"), std::string::npos);
  b = good;
  b[2] = 0;
  b[3] = 0;
  EXPECT_NE(ray_codec_error_of(b).find("0 bins"), std::string::npos);
  b = good;
  b[2] = 0x01;
  b[3] = 0x10;  // 4097
  EXPECT_NE(ray_codec_error_of(b).find("4097 bins"), std::string::npos);
  b = good;
  put_double(b, 36, std::numeric_limits<double>::quiet_NaN());  // direction.x
  EXPECT_NE(ray_codec_error_of(b).find("not finite"), std::string::npos);
  b = good;
  put_double(b, 84, 0.0);
  EXPECT_NE(ray_codec_error_of(b).find("bin length"), std::string::npos);
  b = good;
  put_double(b, 84, std::numeric_limits<double>::infinity());
  EXPECT_NE(ray_codec_error_of(b).find("bin length"), std::string::npos);
  b = good;
  put_double(b, 92, -1.0);
  EXPECT_NE(ray_codec_error_of(b).find("sigma"), std::string::npos);
  b = good;
  put_double(b, 100, std::numeric_limits<double>::infinity());
  EXPECT_NE(ray_codec_error_of(b).find("surface"), std::string::npos);
  // What the reading's flags say is absent must be zero (a ray has one encoding; the fuzzer
  // found a centre of power accepted without a reading).
  ASSERT_EQ(good[108], 0);  // the sample ray carries no reading
  for (const std::size_t at :
       std::initializer_list<std::size_t>{109, 110, 113, 117, 120, 127, 128, 130, 143, 144, 151}) {
    b = good;
    b[at] = 1;
    EXPECT_NE(ray_codec_error_of(b).find("without a reading"), std::string::npos) << at;
  }
  b = good;
  b[108] = 1;  // a reading, but no return
  b[121] = 1;
  EXPECT_NE(ray_codec_error_of(b).find("without a return"), std::string::npos);
}

TEST(PlacedRayCodec, GarbageNeverDecodes) {
  std::uint32_t s = 12345;
  int decoded = 0;
  for (int i = 0; i < 2000; ++i) {
    std::vector<std::uint8_t> b(static_cast<std::size_t>(i % 500));
    for (auto& x : b) {
      s = s * 1664525u + 1013904223u;
      x = static_cast<std::uint8_t>(s >> 24);
    }
    decoded += decode_placed_ray(b) ? 1 : 0;
  }
  EXPECT_EQ(decoded, 0);
}

TEST(PlacedRayCodec, OversizedRaysAreCutAtTheBound) {
  PlacedRay r = sample_ray();
  r.intensities.assign(kMaxPlacedRayBins + 10, 200);
  const auto back = decode_placed_ray(encode_placed_ray(r));
  ASSERT_TRUE(back) << back.error();
  EXPECT_EQ(back->intensities.size(), kMaxPlacedRayBins);
}

}  // namespace
}  // namespace cavemap::mapping
