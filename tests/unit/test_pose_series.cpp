// Headings on the circle and the one read rule every pose channel uses (sample_series.hpp).
#include <gtest/gtest.h>

#include "cavemap/mapping/pose/angles.hpp"
#include "cavemap/mapping/pose/sample_series.hpp"
#include "cavemap/protocol/records/sonar.hpp"

using namespace cavemap::mapping::pose;

namespace {
constexpr std::int64_t kS = 1'000'000'000;
double lin(double a, double b, double f) {
  return a + f * (b - a);
}
}  // namespace

TEST(PoseAngles, WrapAndDeltaStayOnTheCircle) {
  EXPECT_DOUBLE_EQ(wrap_360(370.0), 10.0);
  EXPECT_DOUBLE_EQ(wrap_360(-10.0), 350.0);
  EXPECT_DOUBLE_EQ(wrap_360(360.0), 0.0);
  EXPECT_DOUBLE_EQ(wrap_360(-1e-17), 0.0);  // rounds to 360 first: must still be north
  EXPECT_DOUBLE_EQ(heading_delta_deg(350.0, 10.0), 20.0);
  EXPECT_DOUBLE_EQ(heading_delta_deg(10.0, 350.0), -20.0);
  EXPECT_DOUBLE_EQ(heading_delta_deg(0.0, 180.0), -180.0);
  EXPECT_DOUBLE_EQ(heading_delta_deg(90.0, 90.0), 0.0);
}

TEST(PoseAngles, HeadingInterpolationNeverGoesTheLongWayRound) {
  EXPECT_NEAR(lerp_heading_deg(350.0, 10.0, 0.5), 0.0, 1e-12);
  EXPECT_NEAR(lerp_heading_deg(350.0, 10.0, 0.25), 355.0, 1e-12);
  EXPECT_NEAR(lerp_heading_deg(10.0, 350.0, 0.75), 355.0, 1e-12);
  EXPECT_NEAR(lerp_heading_deg(359.0, 1.0, 0.5), 0.0, 1e-12);
  EXPECT_NEAR(lerp_heading_deg(179.0, 181.0, 0.5), 180.0, 1e-12);
  EXPECT_NEAR(lerp_heading_deg(100.0, 200.0, 0.5), 150.0, 1e-12);
}

// The ping's bearing as degrees from the head's forward, the one conversion the map uses.
double ahead_deg(std::uint16_t bearing) {
  cavemap::protocol::SonarPing p;
  p.bearing = bearing;
  return rad_to_deg(p.head_angle_rad());
}

TEST(PoseAngles, SeanetBearingsFollowTheReference) {
  // docs/protocols (SeaNet bearings): b = 4622 is +80.0° from ahead (rounded to 0.1°: 1422 ·
  // 0.05625 = 79.9875); 3200 ahead, 1600 left, 0 astern.
  EXPECT_NEAR(ahead_deg(4622), 80.0, 0.05);
  EXPECT_DOUBLE_EQ(ahead_deg(4622), 79.9875);
  EXPECT_DOUBLE_EQ(ahead_deg(3200), 0.0);
  EXPECT_DOUBLE_EQ(ahead_deg(4800), 90.0);
  EXPECT_DOUBLE_EQ(ahead_deg(1600), -90.0);
  EXPECT_DOUBLE_EQ(ahead_deg(0), -180.0);
  EXPECT_NEAR(ahead_deg(6399), 179.94375, 1e-12);
}

TEST(PoseSeries, InterpolationIsExactOnALinearSignal) {
  SampleSeries<double> s;
  // x(t) = 3 t - 7, sampled at uneven times.
  for (std::int64_t t : {0LL, 130'000'000LL, 700'000'000LL, 1'000'000'000LL, 1'999'999'999LL}) {
    s.push({t, 3.0 * static_cast<double>(t) / kS - 7.0, 0.5});
  }
  const ReadLimits lim{2 * kS, 0.0};
  for (std::int64_t t = 0; t <= 1'999'999'999; t += 37'000'001) {
    const auto r = s.at(t, lim, lin);
    ASSERT_TRUE(r) << t;
    EXPECT_NEAR(r->value, 3.0 * static_cast<double>(t) / kS - 7.0, 1e-12) << t;
    EXPECT_DOUBLE_EQ(r->sigma, 0.5);
  }
}

TEST(PoseSeries, ExactSampleTimeGivesTheSample) {
  SampleSeries<double> s;
  s.push({kS, 1.0, 0.1});
  s.push({2 * kS, 5.0, 0.3});
  const auto r = s.at(2 * kS, {kS, 1.0}, lin);
  ASSERT_TRUE(r);
  EXPECT_DOUBLE_EQ(r->value, 5.0);
  EXPECT_DOUBLE_EQ(r->sigma, 0.3);
  EXPECT_DOUBLE_EQ(r->age_s, 0.0);
}

TEST(PoseSeries, SigmaGrowsWithTheTimeToTheNearerSample) {
  SampleSeries<double> s;
  s.push({0, 0.0, 1.0});
  s.push({4 * kS, 4.0, 3.0});
  const ReadLimits lim{10 * kS, 0.5};  // 0.5 per second
  const auto r = s.at(kS, lim, lin);
  ASSERT_TRUE(r);
  EXPECT_TRUE(r->interpolated);
  EXPECT_DOUBLE_EQ(r->value, 1.0);
  EXPECT_DOUBLE_EQ(r->age_s, 1.0);
  EXPECT_DOUBLE_EQ(r->sigma, 1.0 + 0.25 * 2.0 + 0.5 * 1.0);
}

TEST(PoseSeries, HoldsTheNearestSampleWithinTheLimitThenUnknown) {
  SampleSeries<double> s;
  s.push({10 * kS, 2.0, 1.0});
  const ReadLimits lim{3 * kS, 0.2};
  const auto after = s.at(12 * kS, lim, lin);
  ASSERT_TRUE(after);
  EXPECT_FALSE(after->interpolated);
  EXPECT_DOUBLE_EQ(after->value, 2.0);  // held, never extrapolated
  EXPECT_DOUBLE_EQ(after->sigma, 1.0 + 0.2 * 2.0);
  const auto before = s.at(8 * kS, lim, lin);  // before the first sample: held back
  ASSERT_TRUE(before);
  EXPECT_DOUBLE_EQ(before->sigma, 1.0 + 0.2 * 2.0);
  EXPECT_TRUE(s.at(13 * kS, lim, lin));
  EXPECT_FALSE(s.at(13 * kS + 1, lim, lin));
  EXPECT_FALSE(s.at(7 * kS - 1, lim, lin));
  EXPECT_FALSE(SampleSeries<double>().at(0, lim, lin));
}

TEST(PoseSeries, AGapWiderThanTheLimitIsNotInterpolatedAcross) {
  SampleSeries<double> s;
  s.push({0, 0.0, 0.0});
  s.push({10 * kS, 100.0, 0.0});
  const ReadLimits lim{2 * kS, 1.0};
  const auto near_first = s.at(1 * kS, lim, lin);
  ASSERT_TRUE(near_first);
  EXPECT_DOUBLE_EQ(near_first->value, 0.0);
  EXPECT_FALSE(near_first->interpolated);
  const auto near_last = s.at(9 * kS, lim, lin);
  ASSERT_TRUE(near_last);
  EXPECT_DOUBLE_EQ(near_last->value, 100.0);
  EXPECT_FALSE(s.at(5 * kS, lim, lin));  // 5 s from either: unknown
}

TEST(PoseSeries, OrderIsCheckedAgainstTheLatestSample) {
  SampleSeries<double> s;
  EXPECT_EQ(s.check(5), SeriesOrder::ok);
  s.push({5, 0.0, 0.0});
  EXPECT_EQ(s.check(5), SeriesOrder::duplicate);
  EXPECT_EQ(s.check(4), SeriesOrder::out_of_order);
  EXPECT_EQ(s.check(6), SeriesOrder::ok);
}

TEST(PoseSeries, PruningKeepsTheSampleThatStillBracketsAndMemoryIsBounded) {
  SampleSeries<double> s;
  for (std::int64_t i = 0; i < 10; ++i) s.push({i * kS, static_cast<double>(i), 0.0});
  s.prune_before(4 * kS + kS / 2);
  ASSERT_EQ(s.size(), 6u);  // 4 .. 9: 4 still brackets 4.5
  EXPECT_NEAR(s.at(4 * kS + kS / 2, {kS, 0.0}, lin)->value, 4.5, 1e-12);
  s.prune_before(100 * kS);
  EXPECT_EQ(s.size(), 1u);  // the last one always stays (it is what a hold holds)

  SampleSeries<double> bounded(3);
  for (std::int64_t i = 0; i < 10; ++i) bounded.push({i, 0.0, 0.0});
  EXPECT_EQ(bounded.size(), 3u);
  EXPECT_EQ(bounded.latest()->t_ns, 9);
}

TEST(PoseSeries, HeadingsInterpolateThroughNorth) {
  SampleSeries<double> s;
  // A steady turn at 20°/s through north: 340 at t=0, 0 at t=1 s, 20 at t=2 s.
  s.push({0, 340.0, 1.0});
  s.push({2 * kS, 20.0, 1.0});
  const ReadLimits lim{2 * kS, 0.0};
  EXPECT_NEAR(s.at(kS, lim, lerp_heading_deg)->value, 0.0, 1e-9);
  EXPECT_NEAR(s.at(kS / 2, lim, lerp_heading_deg)->value, 350.0, 1e-9);
  EXPECT_NEAR(s.at(3 * kS / 2, lim, lerp_heading_deg)->value, 10.0, 1e-9);
}
