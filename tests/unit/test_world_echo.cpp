// The echo model's properties: where a wall lights the bins, what incidence, noise, speckle and
// multipath do, and that a ping is fixed by its seed.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <ostream>
#include <vector>

#include "cavemap/sim/world/cave_world.hpp"
#include "cavemap/sim/world/echo_model.hpp"
#include "cavemap/sim/world/pool_world.hpp"
#include "cavemap/sim/world/survey.hpp"
#include "world_test_checks.hpp"

namespace {

using namespace cavemap::sim::world;
using namespace cavemap::test::world;
constexpr double kBin = 0.0638;  // the 2017 Micron DST's bin at 50 m (docs/protocols/seanet.md §7)
constexpr std::size_t kBins = 794;

EchoOptions narrow(double noise, bool multipath = true) {
  EchoOptions o;
  o.multipath = multipath;
  o.in_plane_width_deg = 3.0;
  o.out_of_plane_width_deg = 3.0;
  o.in_plane_rays = 3;
  o.out_of_plane_rays = 3;
  o.noise_level = noise;
  return o;
}

std::vector<std::uint8_t> render(const EchoModel& m, const World& w, const Beam& b,
                                 std::size_t bins = kBins, std::uint64_t ping = 0,
                                 EchoStats* stats = nullptr) {
  std::vector<std::uint8_t> out(bins);
  m.render(w, b, {bins, kBin, ping}, out, stats);
  return out;
}

std::size_t bin_of(double r) {
  return static_cast<std::size_t>(r / kBin);
}

int max_in(const std::vector<std::uint8_t>& v, double r0, double r1) {
  int best = 0;
  for (std::size_t i = bin_of(r0); i < std::min(bin_of(r1) + 1, v.size()); ++i)
    best = std::max(best, static_cast<int>(v[i]));
  return best;
}

double mean_in(const std::vector<double>& v, double r0, double r1) {
  double sum = 0.0;
  std::size_t n = 0;
  for (std::size_t i = bin_of(r0); i < std::min(bin_of(r1) + 1, v.size()); ++i, ++n) sum += v[i];
  return n ? sum / static_cast<double>(n) : 0.0;
}

// Figure 20's statistic: the mean absolute difference between successive bins, by range.
std::vector<double> successive_difference(const EchoModel& m, const World& w, const Beam& b,
                                          int pings) {
  std::vector<double> acc(kBins, 0.0);
  for (int p = 0; p < pings; ++p) {
    const auto v = render(m, w, b, kBins, static_cast<std::uint64_t>(p));
    for (std::size_t i = 1; i < v.size(); ++i) acc[i] += std::abs(int{v[i]} - int{v[i - 1]});
  }
  for (double& a : acc) a /= pings;
  return acc;
}

// A horizontal scan in the pool, 10 m from the deep end's wall, looking at it.
const Beam kAtNorthWall{{12.5, 40.0, -3.0}, {0, 1, 0}, {0, 0, 1}};

// In the open sea outside the cave, looking out: nothing within 50 m.
Beam open_sea(const CaveWorld& cave) {
  const CaveStation st = cave.at(-20.0);
  return {{st.centre.x, st.centre.y, -10.0}, st.direction * -1.0, {0, 0, 1}};
}

TEST(EchoModel, AWallAtRangeRLightsTheBinsAroundR) {
  const PoolWorld pool;
  const EchoModel m(narrow(0.0, false));
  const auto v = render(m, pool, kAtNorthWall);
  const auto peak = static_cast<std::size_t>(std::max_element(v.begin(), v.end()) - v.begin());
  EXPECT_NEAR((static_cast<double>(peak) + 0.5) * kBin, 10.0, 0.1);
  EXPECT_GT(v[peak], 100);
  // Clean elsewhere: nothing before the wall, nothing behind it (no mirror paths asked for
  // here).
  EXPECT_EQ(max_in(v, 0.0, 9.6), 0);
  EXPECT_EQ(max_in(v, 10.4, 36.0), 0);
}

TEST(EchoModel, ALongerRangeReturnsLess) {
  const PoolWorld pool;
  const EchoModel m(narrow(0.0));
  const auto near = render(m, pool, {{12.5, 45.0, -3.0}, {0, 1, 0}, {0, 0, 1}});
  const auto far = render(m, pool, {{12.5, 30.0, -3.0}, {0, 1, 0}, {0, 0, 1}});
  const int at5 = max_in(near, 4.5, 5.5), at20 = max_in(far, 19.5, 20.5);
  // 0.3 dB/m two-way over 15 m: 4.5 dB, 14 counts.
  EXPECT_NEAR(at5 - at20, 4.5 * 255.0 / 80.0, 2.0);
}

TEST(EchoModel, ObliqueIncidenceLowersTheReturnAndLengthensIt) {
  const PoolWorld pool;
  const EchoModel m(narrow(0.0, false));
  const auto at = [&](double incidence_deg) {
    const double a = incidence_deg * kDeg;
    // Always 10 m from the wall along the beam.
    const Beam b{{12.5, 50.0 - 10.0 * std::cos(a), -3.0}, {std::sin(a), std::cos(a), 0}, {0, 0, 1}};
    return render(m, pool, b);
  };
  const auto square = at(0.0), oblique = at(40.0), grazing = at(65.0);
  const int p0 = max_in(square, 9.0, 11.0), p40 = max_in(oblique, 8.0, 12.0),
            p65 = max_in(grazing, 7.0, 13.0);
  EXPECT_GT(p0, p40 + 20);
  EXPECT_GT(p40, p65);
  const auto lit = [](const std::vector<std::uint8_t>& v) {
    return std::count_if(v.begin(), v.end(), [](std::uint8_t x) { return x > 0; });
  };
  EXPECT_GT(lit(grazing), 2 * lit(square));
  // The model's own lobes: monotone in incidence for every material.
  for (std::size_t k = 0; k < kMaterialCount; ++k) {
    const auto mat = static_cast<Material>(k);
    for (double a = 0.0; a < 85.0; a += 5.0) {
      EXPECT_GE(m.backscatter(mat, a * kDeg), m.backscatter(mat, (a + 5.0) * kDeg));
    }
  }
}

TEST(EchoModel, NearFieldNoiseOnlyNearTheHeadLikeFigure20) {
  const CaveWorld cave;
  const EchoModel m(narrow(1.0));
  const Beam b = open_sea(cave);
  const auto diff = successive_difference(m, cave, b, 60);
  const double near = mean_in(diff, 0.0, 0.5);
  const double medium = mean_in(diff, 5.0, 10.0);
  const double far = mean_in(diff, 25.0, 45.0);
  EXPECT_GT(near, 3.5 * medium) << near << " vs " << medium;  // "extremely large peak near 0"
  EXPECT_GT(far, 1.3 * medium) << far << " vs " << medium;    // "gradual increase" beyond 15 m
  EXPECT_LT(far, near);  // "not as much as ... very close to the ROV"
  // And the levels: the first metre is loud, mid range quiet.
  std::vector<double> level(kBins, 0.0);
  for (int p = 0; p < 60; ++p) {
    const auto v = render(m, cave, b, kBins, static_cast<std::uint64_t>(p));
    for (std::size_t i = 0; i < kBins; ++i) level[i] += v[i] / 60.0;
  }
  EXPECT_GT(mean_in(level, 0.0, 0.5), 120.0);
  EXPECT_LT(mean_in(level, 5.0, 10.0), 20.0);
}

TEST(EchoModel, NoiseLevelZeroIsACleanReturn) {
  const CaveWorld cave;
  const auto clean = render(EchoModel(narrow(0.0)), cave, open_sea(cave));
  EXPECT_EQ(*std::max_element(clean.begin(), clean.end()), 0);
  const auto noisy = render(EchoModel(narrow(1.0)), cave, open_sea(cave));
  EXPECT_GT(*std::max_element(noisy.begin(), noisy.end()), 100);
  // The default beam, noise off: nothing before the first thing it can hit.
  EchoOptions o;
  o.noise_level = 0.0;
  const auto v = render(EchoModel(o), PoolWorld(), kAtNorthWall);
  EXPECT_EQ(max_in(v, 0.0, 1.0), 0);
  EXPECT_GT(max_in(v, 9.5, 10.5), 100);
}

TEST(EchoModel, SpeckleVariesFromPingToPingAroundTheCleanEcho) {
  const PoolWorld pool;
  const auto clean = render(EchoModel(narrow(0.0)), pool, kAtNorthWall);
  const EchoModel noisy(narrow(1.0));
  const std::size_t peak = bin_of(10.0);
  std::vector<int> at_peak;
  for (std::uint64_t p = 0; p < 40; ++p)
    at_peak.push_back(render(noisy, pool, kAtNorthWall, kBins, p)[peak]);
  const auto [lo, hi] = std::minmax_element(at_peak.begin(), at_peak.end());
  EXPECT_GT(*hi - *lo, 10);  // speckle
  double mean = 0.0;
  for (int v : at_peak) mean += v / 40.0;
  EXPECT_NEAR(mean, clean[peak], 15.0);  // around the clean echo (exponential power: ~-2.5 dB)
}

TEST(EchoModel, GhostsAppearBehindTiledWallsInThePoolAndNotInTheCave) {
  EchoOptions on;
  on.noise_level = 0.0;
  EchoOptions off = on;
  off.multipath = false;
  // In the pool, 12.5 m from the east wall, looking at it: the mirror path bounces back across
  // to the west wall (25 m) and returns the same way: a false wall at 12.5 + 25 = 37.5 m.
  const PoolWorld pool;
  const Beam east{{12.5, 40.0, -2.65}, {1, 0, 0}, {0, 0, 1}};
  EchoStats st;
  const auto with = render(EchoModel(on), pool, east, kBins, 0, &st);
  const auto without = render(EchoModel(off), pool, east);
  EXPECT_GT(st.ghosts, 0);
  EXPECT_GT(max_in(with, 36.5, 39.5), 60);
  EXPECT_EQ(max_in(without, 20.0, 50.0), 0);
  EXPECT_GT(max_in(with, 12.0, 13.0), 100);  // the real wall is still there
  // In the cave, low down across it: rock mirrors nothing, so the mirror paths change nothing.
  const CaveWorld cave;
  const CaveStation cs = cave.at(20.0);
  const double h = cs.heading_deg * kDeg;
  const Beam across{{cs.centre.x, cs.centre.y, -17.0}, {std::cos(h), -std::sin(h), 0}, {0, 0, 1}};
  EchoStats cst;
  const auto cave_with = render(EchoModel(on), cave, across, kBins, 0, &cst);
  const auto cave_without = render(EchoModel(off), cave, across);
  EXPECT_GT(cst.hits, 0);
  EXPECT_EQ(cst.ghost_rays, 0);
  EXPECT_EQ(cave_with, cave_without);
  EXPECT_EQ(max_in(cave_with, 10.0, 50.0), 0);
}

TEST(EchoModel, APingIsFixedByItsSeedAndId) {
  const PoolWorld pool;
  const EchoModel a{EchoOptions{}}, b{EchoOptions{}};
  EchoOptions other;
  other.seed = 2;
  const EchoModel c{other};
  EXPECT_EQ(render(a, pool, kAtNorthWall, kBins, 7), render(b, pool, kAtNorthWall, kBins, 7));
  EXPECT_EQ(render(a, pool, kAtNorthWall, kBins, 7), render(a, pool, kAtNorthWall, kBins, 7));
  EXPECT_NE(render(a, pool, kAtNorthWall, kBins, 7), render(a, pool, kAtNorthWall, kBins, 8));
  EXPECT_NE(render(a, pool, kAtNorthWall, kBins, 7), render(c, pool, kAtNorthWall, kBins, 7));
}

TEST(EchoModel, PingIsThePlacedRayOfTheBeam) {
  const PoolWorld pool;
  const EchoModel m;
  const auto ray = m.ping(pool, {{12.5, 40.0, -3.0}, {0, 2, 0}, {0, 0, 3}}, {kBins, kBin, 3}, 42);
  EXPECT_EQ(ray.time_ns, 42);
  EXPECT_EQ(ray.intensities.size(), kBins);
  EXPECT_DOUBLE_EQ(ray.bin_length_m, kBin);
  EXPECT_DOUBLE_EQ(ray.direction.y, 1.0);
  EXPECT_DOUBLE_EQ(ray.plane_normal.z, 1.0);
  const Beam back = beam_of(ray);
  EXPECT_EQ(render(m, pool, back, kBins, 3), ray.intensities);
}

TEST(EchoModel, AHeadInsideTheWallHearsOnlyNoise) {
  const PoolWorld pool;
  const auto v = render(EchoModel(narrow(0.0)), pool, {{12.5, 52.0, -3.0}, {0, -1, 0}, {0, 0, 1}});
  EXPECT_EQ(*std::max_element(v.begin(), v.end()), 0);
}

}  // namespace

namespace {

// Per-bin differences between two renders of the same pings (counts), and the spread of the
// pings' energy ratio.
struct BinDifferences {
  std::size_t bins = 0;      // compared
  std::size_t differ = 0;    // by one count or more
  std::size_t beyond_2 = 0;  // by more than 2 counts
  int max_difference = 0;
  double energy_ratio_min = 1e9, energy_ratio_max = 0;

  void add(const std::vector<std::uint8_t>& a, const std::vector<std::uint8_t>& b) {
    double ea = 0, eb = 0;
    for (std::size_t i = 0; i < a.size(); ++i) {
      const int diff = std::abs(int{a[i]} - int{b[i]});
      ++bins;
      differ += diff > 0;
      beyond_2 += diff > 2;
      max_difference = std::max(max_difference, diff);
      ea += std::pow(10.0, a[i] / (255.0 / 80.0) / 10.0);  // counts to power (0..80 dB)
      eb += std::pow(10.0, b[i] / (255.0 / 80.0) / 10.0);
    }
    energy_ratio_min = std::min(energy_ratio_min, eb / ea);
    energy_ratio_max = std::max(energy_ratio_max, eb / ea);
  }
};

std::ostream& operator<<(std::ostream& os, const BinDifferences& d) {
  return os << d.bins << " bins, " << d.differ << " differ, " << d.beyond_2
            << " by more than 2 counts, at most " << d.max_difference << "; ping energy ratio "
            << d.energy_ratio_min << " .. " << d.energy_ratio_max;
}

}  // namespace

// The bundled tracer is an optimisation, not a model: against the reference (every sub-ray traced
// on its own from the transducer, plain sphere tracing) it renders the same bins, clean (noise 0:
// nothing masks a difference), in both worlds, from every station of their surveys across a
// turn of the head (300 bins of 0.1 m, the demo's head). A sub-ray's hit may move within the
// tracer's hit tolerance (1 mm), and one that grazes an edge within it may hit in one and miss in
// the other: so the yardstick is the reference itself with the head moved by 1 mm along its
// axis. The bundled tracer differs from the reference by less than that (measured: 740 against
// 1273 differing bins of 130,500 in the pool, 1539 against 3784 of 365,400 in the cave, every
// 7th bearing), and by little in any case.
TEST(EchoModel, BundledTracingRendersTheSameBinsAsTheReference) {
  const PoolWorld pool;
  const CaveWorld cave;
  EchoOptions o;
  o.noise_level = 0.0;
  o.bundled_tracing = false;
  const EchoModel reference(o);
  o.bundled_tracing = true;
  const EchoModel bundled(o);
  for (const World* world : {static_cast<const World*>(&pool), static_cast<const World*>(&cave)}) {
    const Survey survey = world == &pool ? pool_survey(pool) : cave_survey(cave);
    BinDifferences fast, moved;
    std::uint64_t id = 0;
    for (const Station& st : survey.stations()) {
      const HeadFrame head = survey.head_at(st.scan_start_s + 1.0);
      for (int p = 0; p < 200; p += 13, ++id) {  // a turn in 1.8 degree steps, every 13th
        const Beam beam = beam_at(head, p * 2.0 * std::numbers::pi / 200.0);
        Beam nudged = beam;
        nudged.origin = beam.origin + cavemap::mapping::normalized(beam.direction) * 0.001;
        std::vector<std::uint8_t> a(300), b(300), c(300);
        reference.render(*world, beam, {300, 0.1, id}, a);
        bundled.render(*world, beam, {300, 0.1, id}, b);
        reference.render(*world, nudged, {300, 0.1, id}, c);
        fast.add(a, b);
        moved.add(a, c);
      }
    }
    SCOPED_TRACE(testing::Message() << world->name() << ": bundled against the reference: " << fast
                                    << "; the reference moved 1 mm: " << moved);
    ASSERT_GT(fast.bins, 50'000u);
    EXPECT_LE(fast.differ, moved.differ);
    EXPECT_LE(fast.beyond_2, moved.beyond_2);
    EXPECT_LE(fast.differ, fast.bins / 100);     // at most 1 % of the bins differ at all
    EXPECT_LE(fast.beyond_2, fast.bins / 2000);  // 0.05 % by more than 2 counts
    EXPECT_LE(fast.max_difference, 16);
    EXPECT_GT(fast.energy_ratio_min, 0.92);
    EXPECT_LT(fast.energy_ratio_max, 1.08);
  }
}
