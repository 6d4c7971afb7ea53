// The cell update rule against the thesis's formula (§2.2): odds(p') = odds(p) · odds(p_s).
#include <algorithm>
#include <cmath>

#include <gtest/gtest.h>

#include "cavemap/mapping/log_odds.hpp"

namespace cavemap::mapping {
namespace {

double thesis_update(double p, double ps) {
  const double m = p / (1.0 - p) * (ps / (1.0 - ps));
  return m / (1.0 + m);
}

TEST(MapLogOdds, UnknownIsExactlyOneHalf) {
  const LogOddsScale s;
  EXPECT_EQ(kUnknownCell, 128);
  EXPECT_EQ(s.probability(kUnknownCell), 0.5);
  EXPECT_EQ(s.value_for(0.5), kUnknownCell);
  EXPECT_EQ(s.delta_for(0.5), 0);  // p_s = 0.5 changes nothing
}

TEST(MapLogOdds, DefaultClampsAreOctomaps) {
  const LogOddsScale d;
  const LogOddsScale o = LogOddsScale::with_clamps(0.1192, 0.971);
  EXPECT_EQ(d, o);
  EXPECT_NEAR(d.probability(d.clamp_lo), 0.1192, 0.002);
  EXPECT_NEAR(d.probability(d.clamp_hi), 0.971, 0.001);
  // Rounded inward: never beyond what was asked.
  EXPECT_GE(d.probability(d.clamp_lo), 0.1192);
  EXPECT_LE(d.probability(d.clamp_hi), 0.971);
}

TEST(MapLogOdds, FollowsTheThesisFormulaWithinQuantisation) {
  // Wide clamps, so only the rule itself is under test.
  LogOddsScale s;
  s.clamp_lo = 0;
  s.clamp_hi = 255;
  const double measurements[] = {0.05, 0.2, 0.4, 0.45, 0.52, 0.6, 0.7, 0.85, 0.95};
  for (const double ps : measurements) {
    std::uint8_t v = kUnknownCell;
    double p = 0.5;
    const int d = s.delta_for(ps);
    for (int n = 1; n <= 3; ++n) {
      v = s.apply(v, d);
      p = thesis_update(p, ps);
      // Exactly n integer deltas, saturating at the ends of the byte instead of wrapping.
      EXPECT_EQ(v, std::clamp(128 + n * d, 0, 255)) << ps;
      if (std::abs(std::log(p / (1.0 - p))) > 120 * s.step) break;  // beyond what a byte holds
      // The byte holds n·round(logit(p_s)/step) steps: at most n half-steps from the exact value.
      EXPECT_NEAR(s.log_odds(v), std::log(p / (1.0 - p)), n * 0.5 * s.step + 1e-12)
          << "p_s " << ps << " after " << n << " updates";
    }
  }
}

TEST(MapLogOdds, UpdatesCommuteWithinTheClamps) {
  LogOddsScale s;
  s.clamp_lo = 0;
  s.clamp_hi = 255;
  const std::uint8_t a = s.apply(s.apply(100, 20), -7);
  const std::uint8_t b = s.apply(s.apply(100, -7), 20);
  EXPECT_EQ(a, b);
  EXPECT_EQ(a, 113);
}

TEST(MapLogOdds, ClampsHoldAndNeverPushAgainstTheEvidence) {
  const LogOddsScale s;  // 64..240
  EXPECT_EQ(s.apply(235, 20), 240);
  EXPECT_EQ(s.apply(70, -20), 64);
  EXPECT_EQ(s.apply(240, 5), 240);
  // A value set beyond a clamp (e.g. by wall filling) is not pulled back by agreeing evidence...
  EXPECT_EQ(s.apply(250, 5), 250);
  EXPECT_EQ(s.apply(10, -5), 10);
  // ...and moves normally with disagreeing evidence.
  EXPECT_EQ(s.apply(250, -5), 245);
  EXPECT_EQ(s.apply(10, 5), 15);
  // The extremes of the byte do not wrap.
  LogOddsScale wide;
  wide.clamp_lo = 0;
  wide.clamp_hi = 255;
  EXPECT_EQ(wide.apply(250, 127), 255);
  EXPECT_EQ(wide.apply(3, -127), 0);
}

TEST(MapLogOdds, DeltaRoundsAndSaturates) {
  const LogOddsScale s;
  EXPECT_EQ(s.delta_for(0.7), 27);   // logit 0.847 · 32 = 27.1
  EXPECT_EQ(s.delta_for(0.4), -13);  // −0.405 · 32 = −12.97
  EXPECT_EQ(s.delta_for(0.999999), 127);
  EXPECT_EQ(s.delta_for(0.000001), -127);
  EXPECT_EQ(s.delta_for(1.0 - 0.3), -s.delta_for(0.3));
}

}  // namespace
}  // namespace cavemap::mapping
