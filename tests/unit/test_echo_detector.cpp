// The echo detector (echo_detector.hpp) on synthetic pings whose backgrounds have a median and
// 16th percentile known by construction, so every threshold below is worked out by hand from
// the documented rule max(min_threshold, median + sigma_factor · max(median − q16, min_spread))
// with `worked_rule()`'s parameters (60 counts, 3.5, 6 counts; runs of 2 bins). The shipped
// defaults are tuned on the simulated surveys (docs/accuracy.md); the rule is what these tests pin.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <functional>
#include <limits>
#include <stdexcept>
#include <vector>

#include "cavemap/mapping/echo_detector.hpp"

namespace cavemap::mapping {
namespace {

using Ping = std::vector<std::uint8_t>;
constexpr double kBin = 0.1;  // m: 300 bins are 30 m
constexpr int kBins = 300;
constexpr int kWarmup = 64;  // the default warm-up

// The parameters every hand-worked figure below uses, with `change` applied.
EchoDetectorParams worked_rule(const std::function<void(EchoDetectorParams&)>& change = {}) {
  EchoDetectorParams p;
  p.min_threshold = 60.0;
  p.sigma_factor = 3.5;
  p.min_spread = 6.0;
  p.min_run_bins = 2;
  if (change) change(p);
  return p;
}

// A quarter of the pings (k % 4 == 0) low, the rest high: over the 64 warm-up pings 16 low and
// 48 high, so the median is `high` and the 16th percentile (the 11th of 64) is `low`.
std::uint8_t two_level(int k, int low, int high) {
  return static_cast<std::uint8_t>(k % 4 == 0 ? low : high);
}

// The floor used by most tests: 40 or 50 counts at every bin. Median 50, q16 40, spread 10:
// the threshold is 50 + 3.5 · 10 = 85 counts everywhere.
Ping floor_ping(int k) {
  return Ping(kBins, two_level(k, 40, 50));
}

void put(Ping& ping, int first_bin, std::initializer_list<int> echo) {
  int i = first_bin;
  for (const int v : echo) ping[static_cast<std::size_t>(i++)] = static_cast<std::uint8_t>(v);
}

// Feeds pings 0 .. n-1 of `background`; expects each to be a learning reading.
void warm_up(EchoDetector& d, const std::function<Ping(int)>& background, int n = kWarmup) {
  for (int k = 0; k < n; ++k) {
    const PingReading r = d.read(background(k), kBin);
    ASSERT_TRUE(r.learning) << "ping " << k;
    ASSERT_FALSE(r.first) << "ping " << k;
  }
}

TEST(EchoDetector, LearnsForItsWarmUpPingsThenFindsTheWallAtBin150) {
  EchoDetector d(worked_rule());
  for (int k = 0; k < kWarmup; ++k) {
    const PingReading r = d.read(floor_ping(k), kBin);
    EXPECT_TRUE(r.learning) << k;
    EXPECT_FALSE(r.first) << k;
    EXPECT_FALSE(r.blocked_in_near_field) << k;
    // 0.75 m of 0.1 m bins: bins 0..6 (centres 0.05 .. 0.65 m) are nearer than min_range_m.
    EXPECT_EQ(r.near_field_bins, 7) << k;
    if (k == kWarmup - 2) {
      EXPECT_EQ(d.threshold(20), 60.0) << "the floor before warm-up";
    }
  }
  EXPECT_EQ(d.pings_learnt(), 64u);
  EXPECT_EQ(d.threshold(20), 85.0);
  EXPECT_EQ(d.near_field_bins(), 7);

  Ping p = floor_ping(kWarmup);
  put(p, 150, {120, 150, 130});
  const PingReading r = d.read(p, kBin);
  EXPECT_FALSE(r.learning);
  EXPECT_FALSE(r.blocked_in_near_field);
  EXPECT_EQ(r.near_field_bins, 7);
  ASSERT_TRUE(r.first);
  EXPECT_EQ(r.first->first_bin, 150);
  EXPECT_EQ(r.first->peak_bin, 151);
  EXPECT_EQ(r.first->last_bin, 152);
  EXPECT_EQ(r.first->peak, 150);
  // Counts are dB (255 = 80 dB): 120 and 130 are 9.41 dB and 6.27 dB below the peak, powers
  // 0.1145 and 0.2358 of it. Centre of power: (150.5·0.1145 + 151.5 + 152.5·0.2358) / 1.3503
  // = 151.59 bins (weighted by counts instead it would be 151.51).
  EXPECT_NEAR(r.first->centroid_bin, 151.59, 0.01);
}

TEST(EchoDetector, ACentroidIsWeightedByPowerNotByCounts) {
  EchoDetector d(worked_rule([](auto& q) { q.adaptive = false; }));
  Ping p(kBins, 20);
  put(p, 100, {150, 150});  // two equal bins: the boundary between them
  put(p, 200, {150, 150, 118});
  PingReading r = d.read(p, kBin);
  ASSERT_TRUE(r.first);
  EXPECT_DOUBLE_EQ(r.first->centroid_bin, 101.0);
  EXPECT_EQ(r.first->peak_bin, 100);  // the first of equal peaks
  p[100] = p[101] = 20;
  r = d.read(p, kBin);
  ASSERT_TRUE(r.first);
  // 118 is 32 counts (10.04 dB) down, a power of 0.0991: (200.5 + 201.5 + 202.5·0.0991) /
  // 2.0991 = 201.07 (by counts: 201.42).
  EXPECT_NEAR(r.first->centroid_bin, 201.07, 0.01);
  EXPECT_EQ(r.first->last_bin, 202);
}

TEST(EchoDetector, WallsInTheUpperHalfOfThePingsDoNotRaiseTheThreshold) {
  // A wall at bins 150..152 in an eighth of the warm-up pings (k % 8 == 1, all high-floor
  // pings): those bins hold 16 × 40, 40 × 50 and 8 × the wall, the median is still 50 and the
  // 16th percentile 40.
  EchoDetector d(worked_rule());
  warm_up(d, [](int k) {
    Ping p = floor_ping(k);
    if (k % 8 == 1) put(p, 150, {200, 220, 200});
    return p;
  });
  EXPECT_EQ(d.threshold(151), 85.0);
  Ping p = floor_ping(kWarmup);
  put(p, 150, {90, 90});
  const PingReading r = d.read(p, kBin);
  ASSERT_TRUE(r.first);
  EXPECT_EQ(r.first->first_bin, 150);
}

TEST(EchoDetector, AWallInEveryPingIsBackgroundButDoesNotMakeThePingNearField) {
  // A head that does not turn, staring at the same wall: at bins 150..152 every warm-up ping
  // holds 120, 150, 130, so their medians are the wall and their thresholds 120 + 21, 150 + 21
  // (above ring_down_counts) and 130 + 21. The wall is the background now; but the bins before
  // it are as quiet as ever, and a wall that comes nearer is a return, not a wall inside a
  // near field reaching out to 15 m.
  EchoDetector d(worked_rule());
  warm_up(d, [](int k) {
    Ping p = floor_ping(k);
    put(p, 150, {120, 150, 130});
    return p;
  });
  EXPECT_EQ(d.threshold(150), 141.0);
  EXPECT_EQ(d.threshold(151), 171.0);
  EXPECT_EQ(d.threshold(152), 151.0);
  EXPECT_EQ(d.near_field_bins(), 7);
  Ping p = floor_ping(kWarmup);
  put(p, 150, {120, 150, 130});
  PingReading r = d.read(p, kBin);
  EXPECT_FALSE(r.first);
  EXPECT_FALSE(r.blocked_in_near_field);
  EXPECT_EQ(r.near_field_bins, 7);
  put(p, 100, {120, 120});
  r = d.read(p, kBin);
  EXPECT_FALSE(r.blocked_in_near_field);
  ASSERT_TRUE(r.first);
  EXPECT_EQ(r.first->first_bin, 100);
}

TEST(EchoDetector, TheThresholdIsReachedAtItsValueAndNotBelow) {
  EchoDetector d(worked_rule());
  warm_up(d, floor_ping);
  Ping p = floor_ping(kWarmup);
  put(p, 150, {84, 84});
  EXPECT_FALSE(d.read(p, kBin).first) << "84 < 85";
  put(p, 150, {85, 85});
  const PingReading r = d.read(p, kBin);
  ASSERT_TRUE(r.first) << "85 >= 85";
  EXPECT_EQ(r.first->first_bin, 150);
  EXPECT_EQ(r.first->last_bin, 151);
}

TEST(EchoDetector, AReturnIsTheFirstRunOfMinRunBins) {
  const auto ping = [] {
    Ping p = floor_ping(kWarmup);
    put(p, 100, {255});                 // a lone spike (speckle, interference)
    put(p, 120, {200, 50, 200});        // two single bins with a gap
    put(p, 140, {200, 200});            // a run of two
    put(p, 150, {100, 180, 200, 120});  // a run of four
    return p;
  };
  {
    EchoDetector d(worked_rule());  // min_run_bins = 2
    warm_up(d, floor_ping);
    const PingReading r = d.read(ping(), kBin);
    ASSERT_TRUE(r.first);
    EXPECT_EQ(r.first->first_bin, 140);
    EXPECT_EQ(r.first->last_bin, 141);
  }
  {
    EchoDetector d(worked_rule([](auto& q) { q.min_run_bins = 1; }));
    warm_up(d, floor_ping);
    const PingReading r = d.read(ping(), kBin);
    ASSERT_TRUE(r.first);
    EXPECT_EQ(r.first->first_bin, 100);
    EXPECT_EQ(r.first->last_bin, 100);
    EXPECT_EQ(r.first->peak, 255);
    EXPECT_DOUBLE_EQ(r.first->centroid_bin, 100.5);
  }
  {
    EchoDetector d(worked_rule([](auto& q) { q.min_run_bins = 3; }));
    warm_up(d, floor_ping);
    const PingReading r = d.read(ping(), kBin);
    ASSERT_TRUE(r.first);
    EXPECT_EQ(r.first->first_bin, 150);
    EXPECT_EQ(r.first->peak_bin, 152);
    EXPECT_EQ(r.first->last_bin, 153);  // the run goes on past the bins that confirmed it
    EXPECT_EQ(r.first->peak, 200);
  }
}

TEST(EchoDetector, ASecondReturnIsTheNextRunAfterAGapBelowTheThreshold) {
  // Threshold 85 everywhere (floor_ping). The first run at 140..142; the next runs: 144..145
  // (one bin below the threshold between: part of the first return, not a second), 150..151
  // (the gap 143 and 146..149 holds five bins below), and 170..172.
  Ping p = floor_ping(kWarmup);
  put(p, 140, {200, 180, 150});
  put(p, 144, {150, 150});
  put(p, 150, {120, 160, 50});
  put(p, 170, {200, 220, 200});
  {
    EchoDetector d(worked_rule());  // max_returns 2, min_gap_bins 2
    warm_up(d, floor_ping);
    const PingReading r = d.read(p, kBin);
    ASSERT_TRUE(r.first);
    EXPECT_EQ(r.first->first_bin, 140);
    EXPECT_EQ(r.first->last_bin, 142);
    ASSERT_TRUE(r.second);
    // 144..145 is preceded by one bin below the threshold only; 150 by five: the second return.
    EXPECT_EQ(r.second->first_bin, 150);
    EXPECT_EQ(r.second->peak_bin, 151);
    EXPECT_EQ(r.second->last_bin, 151);
    EXPECT_EQ(r.second->peak, 160);
  }
  {
    EchoDetector d(worked_rule(
        [](auto& q) { q.min_gap_bins = 8; }));  // 143..149 holds 5 below: 170 is the second
    warm_up(d, floor_ping);
    const PingReading r = d.read(p, kBin);
    ASSERT_TRUE(r.second);
    EXPECT_EQ(r.second->first_bin, 170);
    EXPECT_EQ(r.second->peak, 220);
  }
  {
    EchoDetector d(worked_rule([](auto& q) { q.max_returns = 1; }));
    warm_up(d, floor_ping);
    const PingReading r = d.read(p, kBin);
    ASSERT_TRUE(r.first);
    EXPECT_FALSE(r.second);
  }
  {
    // No second without a first, and none when nothing follows the first.
    EchoDetector d(worked_rule());
    warm_up(d, floor_ping);
    EXPECT_FALSE(d.read(floor_ping(kWarmup), kBin).second);
    Ping one = floor_ping(kWarmup);
    put(one, 140, {200, 200});
    const PingReading r = d.read(one, kBin);
    ASSERT_TRUE(r.first);
    EXPECT_FALSE(r.second);
  }
}

// Four ranges with their own backgrounds:
//   bins   0..99  40/50 counts: median 50, q16 40          -> 50 + 3.5 · 10 = 85
//   bins 100..199 a steady 50: median = q16, spread min 6  -> 50 + 3.5 · 6  = 71
//   bins 200..249 90/100: median 100, q16 90               -> 100 + 35      = 135
//   bins 250..299 a steady 10                              -> 10 + 21 < 60  = 60 (the floor)
// (The ring-down fit sees a rising median and adds nothing.)
Ping ranges_ping(int k) {
  Ping p(kBins);
  for (int i = 0; i < kBins; ++i) {
    const int v = i < 100   ? two_level(k, 40, 50)
                  : i < 200 ? 50
                  : i < 250 ? two_level(k, 90, 100)
                            : 10;
    p[static_cast<std::size_t>(i)] = static_cast<std::uint8_t>(v);
  }
  return p;
}

TEST(EchoDetector, TheThresholdFollowsEachRangesOwnBackground) {
  EchoDetector d(worked_rule());
  warm_up(d, ranges_ping);
  EXPECT_EQ(d.threshold(50), 85.0);
  EXPECT_EQ(d.threshold(150), 71.0);
  EXPECT_EQ(d.threshold(225), 135.0);
  EXPECT_EQ(d.threshold(275), 60.0);
  EXPECT_EQ(d.threshold(5000), 60.0) << "beyond the ping: the floor";

  const auto first_of = [&](int bin, int value) -> std::optional<int> {
    Ping p = ranges_ping(kWarmup + 1);  // a high-level ping
    put(p, bin, {value, value});
    const PingReading r = d.read(p, kBin);
    if (!r.first) return std::nullopt;
    return r.first->first_bin;
  };
  // The same 120-count wall is found where the background is quiet and lost where it is loud.
  EXPECT_EQ(first_of(60, 120), 60);
  EXPECT_EQ(first_of(230, 120), std::nullopt);
  EXPECT_EQ(first_of(230, 135), 230);
  EXPECT_EQ(first_of(160, 71), 160);
  EXPECT_EQ(first_of(160, 70), std::nullopt);
  EXPECT_EQ(first_of(270, 60), 270);
  EXPECT_EQ(first_of(270, 59), std::nullopt);
}

// A ring-down fading by 6 counts a bin from 200 at bin 7 (the first bin read) to 68 at bin 29,
// each bin 10 counts lower in a quarter of the pings; beyond, a floor of 15/25 counts.
//   ring-down thresholds: m + 3.5 · 10 = 235 − 6 (i − 7): above 160 up to bin 19, so the near
//   field is bins 0..19;
//   the floor's: max(60, 25 + 3.5 · 10) = 60, and its median (25) is below half the floor
//   (30), so the line is fitted over bins 7..29: slope −6, spread 10, and carried on as
//   235 − 6 (i − 7) while above 60: 97, 91, 85, 79, 73, 67, 61 at bins 30..36.
Ping ring_down_ping(int k) {
  Ping p(kBins);
  for (int i = 0; i < kBins; ++i) {
    int v = 255;  // bins 0..6: the transmit pulse, never read
    if (i >= 7 && i < 30) v = 200 - 6 * (i - 7) - (k % 4 == 0 ? 10 : 0);
    if (i >= 30) v = two_level(k, 15, 25);
    p[static_cast<std::size_t>(i)] = static_cast<std::uint8_t>(v);
  }
  return p;
}

TEST(EchoDetector, TheRingDownIsNearFieldAndItsFittedTailRaisesTheThreshold) {
  EchoDetector d(worked_rule());
  warm_up(d, ring_down_ping);
  EXPECT_EQ(d.near_field_bins(), 20);
  EXPECT_EQ(d.threshold(7), 235.0);
  EXPECT_EQ(d.threshold(19), 163.0);
  EXPECT_EQ(d.threshold(20), 157.0);
  EXPECT_EQ(d.threshold(29), 103.0);
  EXPECT_EQ(d.threshold(30), 97.0);
  EXPECT_EQ(d.threshold(36), 61.0);
  EXPECT_EQ(d.threshold(37), 60.0);

  const auto read_with = [&](int bin, std::initializer_list<int> echo) {
    Ping p = ring_down_ping(kWarmup + 1);
    put(p, bin, echo);
    return d.read(p, kBin);
  };
  // A plain ping: the ring-down itself is no return.
  PingReading r = read_with(0, {});
  EXPECT_FALSE(r.first);
  EXPECT_FALSE(r.blocked_in_near_field);
  EXPECT_EQ(r.near_field_bins, 20);
  // 90 counts at bins 31..32: bin 31's tail threshold (91) is above it, so no run of two.
  EXPECT_FALSE(read_with(31, {90, 90}).first);
  // At bins 33..34 (thresholds 79, 73) it is a wall.
  r = read_with(33, {90, 90});
  ASSERT_TRUE(r.first);
  EXPECT_EQ(r.first->first_bin, 33);
}

TEST(EchoDetector, AWallInsideTheNearFieldBlocksThePing) {
  EchoDetector d(worked_rule());
  warm_up(d, ring_down_ping);
  const auto read_with = [&](int bin) {
    Ping p = ring_down_ping(kWarmup + 1);
    put(p, bin, {255, 255});
    put(p, 150, {200, 200});  // a wall farther out, that must not be reported
    return d.read(p, kBin);
  };
  PingReading r = read_with(12);
  EXPECT_TRUE(r.blocked_in_near_field);
  EXPECT_FALSE(r.first);
  EXPECT_FALSE(r.learning);
  r = read_with(19);  // its leading edge is the near field's last bin
  EXPECT_TRUE(r.blocked_in_near_field);
  EXPECT_FALSE(r.first);
  r = read_with(20);  // the first bin past it
  EXPECT_FALSE(r.blocked_in_near_field);
  ASSERT_TRUE(r.first);
  EXPECT_EQ(r.first->first_bin, 20);
  // Inside min_range_m nothing is read at all, not even a wall.
  r = read_with(3);
  EXPECT_FALSE(r.blocked_in_near_field);
  ASSERT_TRUE(r.first);
  EXPECT_EQ(r.first->first_bin, 150);
}

TEST(EchoDetector, ANewGeometryStartsTheLearningOver) {
  EchoDetector d(worked_rule());
  warm_up(d, floor_ping);
  ASSERT_EQ(d.threshold(20), 85.0);
  // Fewer bins.
  PingReading r = d.read(Ping(200, 50), kBin);
  EXPECT_TRUE(r.learning);
  EXPECT_EQ(d.pings_learnt(), 1u);
  EXPECT_EQ(d.threshold(20), 60.0);
  // The same bins, another bin length: 0.75 m of 0.05 m bins is 15 bins.
  r = d.read(Ping(200, 50), 0.05);
  EXPECT_TRUE(r.learning);
  EXPECT_EQ(r.near_field_bins, 15);
  EXPECT_EQ(d.pings_learnt(), 1u);
  EXPECT_EQ(d.bin_length_m(), 0.05);
  // The same geometry again goes on learning.
  r = d.read(Ping(200, 50), 0.05);
  EXPECT_TRUE(r.learning);
  EXPECT_EQ(d.pings_learnt(), 2u);
  // Back to the first: learnt afresh, 64 more pings before any evidence.
  warm_up(d, floor_ping);
  Ping p = floor_ping(kWarmup);
  put(p, 150, {120, 120});
  r = d.read(p, kBin);
  EXPECT_FALSE(r.learning);
  ASSERT_TRUE(r.first);
  EXPECT_EQ(r.first->first_bin, 150);
}

TEST(EchoDetector, WithoutAdaptationTheFloorAndNearFieldAloneAreUsed) {
  EchoDetector d(worked_rule([](auto& q) { q.adaptive = false; }));
  // The very first ping is read, against 60 counts at every range.
  Ping p(kBins, 50);
  put(p, 150, {61, 61});
  PingReading r = d.read(p, kBin);
  EXPECT_FALSE(r.learning);
  EXPECT_EQ(r.near_field_bins, 7);
  ASSERT_TRUE(r.first);
  EXPECT_EQ(r.first->first_bin, 150);
  EXPECT_EQ(d.pings_learnt(), 0u);
  // Nothing is learnt from a loud background: 70 counts everywhere is a wall at the first bin
  // read, however many pings of it come.
  for (int k = 0; k < 100; ++k) r = d.read(Ping(kBins, 70), kBin);
  ASSERT_TRUE(r.first);
  EXPECT_EQ(r.first->first_bin, 7);
  EXPECT_EQ(r.first->last_bin, kBins - 1);
  EXPECT_EQ(d.threshold(150), 60.0);
  EXPECT_EQ(d.pings_learnt(), 0u);
}

TEST(EchoDetector, AnOldBackgroundIsForgottenWithinItsMemory) {
  // 2000 pings of the 40/50 floor, then 600 of a steady 20. Every 512 pings (the memory) the
  // histogram is halved: at the refresh after ping 2592 it holds 244 old and 300 new, so the
  // median is 20 and the threshold the floor, 60. A detector that never forgot would still
  // hold 2000 old against 592 new: median 50, q16 20, a threshold of 155.
  EchoDetector d(worked_rule());
  for (int k = 0; k < 2000; ++k) d.read(floor_ping(k), kBin);
  Ping probe = floor_ping(1);
  put(probe, 150, {70, 70});
  EXPECT_FALSE(d.read(probe, kBin).first);
  for (int k = 0; k < 599; ++k) d.read(Ping(kBins, 20), kBin);
  EXPECT_EQ(d.threshold(150), 60.0);
  Ping p(kBins, 20);
  put(p, 150, {70, 70});
  const PingReading r = d.read(p, kBin);
  ASSERT_TRUE(r.first);
  EXPECT_EQ(r.first->first_bin, 150);
}

TEST(EchoDetector, TheSamePingsGiveTheSameReadings) {
  EchoDetector a, b;
  for (int k = 0; k < 200; ++k) {
    Ping p = ranges_ping(k);
    if (k % 3 == 0) put(p, 40 + k % 50, {100 + k % 100, 200, 90});
    ASSERT_EQ(a.read(p, kBin), b.read(p, kBin)) << k;
  }
  for (int i = 0; i < kBins; ++i) {
    EXPECT_EQ(a.threshold(static_cast<std::size_t>(i)), b.threshold(static_cast<std::size_t>(i)));
  }
}

TEST(EchoDetector, ABinLengthThatIsNotALengthGivesNoEvidence) {
  EchoDetector d(worked_rule([](auto& q) { q.adaptive = false; }));
  Ping p(kBins, 20);
  put(p, 150, {200, 200});
  for (const double bad : {0.0, -0.1, std::numeric_limits<double>::quiet_NaN(),
                           std::numeric_limits<double>::infinity()}) {
    const PingReading r = d.read(p, bad);
    EXPECT_FALSE(r.first) << bad;
    EXPECT_EQ(r.near_field_bins, kBins) << bad;
  }
  // A usable one afterwards reads normally.
  const PingReading r = d.read(p, kBin);
  ASSERT_TRUE(r.first);
  EXPECT_EQ(r.first->first_bin, 150);
  // An empty ping has nothing to read.
  EXPECT_EQ(d.read({}, kBin), PingReading{});
}

// The shipped defaults against a floor that rises with range, as a head's gain does (the
// simulated head's noise, docs/worlds.md): 20/30 counts to bin 149, 8/28 beyond. Speckle's
// spread in counts is about the same at any level (its spread in dB is), so 3.5 spreads put
// the far threshold at 28 + 3.5 · 20 = 98 counts, above a far wall met obliquely; the
// defaults' 2 spreads at 28 + 2 · 20 = 68, and a run of 3 bins keeps a two-bin spike out.
TEST(EchoDetector, TheDefaultsFindAWeakFarWallOverARisingFloor) {
  const auto rising = [](int k) {
    Ping p(kBins);
    for (int i = 0; i < kBins; ++i) {
      p[static_cast<std::size_t>(i)] = i < 150 ? two_level(k, 20, 30) : two_level(k, 8, 28);
    }
    return p;
  };
  EchoDetector d;
  warm_up(d, rising);
  EXPECT_EQ(d.threshold(100), 62.0);  // max(62, 30 + 2 · 10)
  EXPECT_EQ(d.threshold(250), 68.0);
  Ping far_wall = rising(kWarmup + 1);
  put(far_wall, 250, {80, 85, 80});
  const PingReading r = d.read(far_wall, kBin);
  ASSERT_TRUE(r.first);
  EXPECT_EQ(r.first->first_bin, 250);
  Ping spike = rising(kWarmup + 1);
  put(spike, 250, {80, 85});
  EXPECT_FALSE(d.read(spike, kBin).first);
  EchoDetector strict(worked_rule());
  warm_up(strict, rising);
  EXPECT_EQ(strict.threshold(250), 98.0);
  EXPECT_FALSE(strict.read(far_wall, kBin).first);
}

TEST(EchoDetector, ValidateNamesEachBadParameter) {
  EXPECT_EQ(validate(EchoDetectorParams{}), "");
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();
  struct Case {
    std::function<void(EchoDetectorParams&)> set;
    const char* names;
  };
  const std::vector<Case> cases = {
      {[](auto& p) { p.min_threshold = 0.5; }, "min_threshold"},
      {[](auto& p) { p.min_threshold = 256.0; }, "min_threshold"},
      {[&](auto& p) { p.min_threshold = nan; }, "min_threshold"},
      {[](auto& p) { p.sigma_factor = -0.1; }, "sigma_factor"},
      {[](auto& p) { p.sigma_factor = 20.5; }, "sigma_factor"},
      {[&](auto& p) { p.sigma_factor = nan; }, "sigma_factor"},
      {[](auto& p) { p.min_spread = -1.0; }, "min_spread"},
      {[](auto& p) { p.min_spread = 256.0; }, "min_spread"},
      {[](auto& p) { p.ring_down_counts = 59.0; }, "ring_down_counts"},  // below min_threshold
      {[](auto& p) { p.ring_down_counts = 257.0; }, "ring_down_counts"},
      {[](auto& p) { p.min_range_m = -0.01; }, "min range"},
      {[&](auto& p) { p.min_range_m = inf; }, "min range"},
      {[&](auto& p) { p.min_range_m = nan; }, "min range"},
      {[](auto& p) { p.min_run_bins = 0; }, "min_run_bins"},
      {[](auto& p) { p.min_run_bins = 17; }, "min_run_bins"},
      {[](auto& p) { p.max_returns = 0; }, "max_returns"},
      {[](auto& p) { p.max_returns = 3; }, "max_returns"},
      {[](auto& p) { p.min_gap_bins = 0; }, "min_gap_bins"},
      {[](auto& p) { p.min_gap_bins = 65; }, "min_gap_bins"},
      {[](auto& p) { p.warmup_pings = 0; }, "warmup_pings"},
      {[](auto& p) { p.memory_pings = 63; }, "memory_pings"},  // below the warm-up (64)
  };
  for (const Case& c : cases) {
    EchoDetectorParams p;
    c.set(p);
    const std::string why = validate(p);
    EXPECT_NE(why.find(c.names), std::string::npos) << c.names << ": \"" << why << "\"";
    EXPECT_THROW(EchoDetector{p}, std::invalid_argument) << c.names;
  }
  // The edges of each range are usable.
  EXPECT_EQ(validate({.min_threshold = 1.0, .ring_down_counts = 1.0}), "");
  EXPECT_EQ(validate({.min_threshold = 255.0,
                      .sigma_factor = 20.0,
                      .min_spread = 255.0,
                      .ring_down_counts = 256.0,
                      .min_range_m = 0.0,
                      .min_run_bins = 16,
                      .warmup_pings = 1,
                      .memory_pings = 1}),
            "");
}

}  // namespace
}  // namespace cavemap::mapping
