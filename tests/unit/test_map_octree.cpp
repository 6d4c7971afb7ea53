// The hybrid octree on its own: cells, brick boundaries, negative and extreme keys, growth,
// iteration, statistics and change tracking.
#include <algorithm>
#include <cstdint>
#include <limits>
#include <map>
#include <random>
#include <set>
#include <tuple>
#include <vector>

#include <gtest/gtest.h>

#include "cavemap/mapping/octree_map.hpp"

namespace cavemap::mapping {
namespace {

constexpr std::int32_t kMin = std::numeric_limits<std::int32_t>::min();
constexpr std::int32_t kMax = std::numeric_limits<std::int32_t>::max();

template <class T>
class MapOctree : public ::testing::Test {};
using BrickSizes =
    ::testing::Types<BasicOctreeMap<1>, BasicOctreeMap<3>, BasicOctreeMap<4>, BasicOctreeMap<5>>;
TYPED_TEST_SUITE(MapOctree, BrickSizes);

TYPED_TEST(MapOctree, EmptyMapIsUnknownEverywhere) {
  TypeParam m;
  EXPECT_TRUE(m.empty());
  for (const CellKey k : {CellKey{0, 0, 0}, CellKey{-1, -1, -1}, CellKey{kMin, kMax, 0}}) {
    EXPECT_EQ(m.get(k), kUnknownCell);
    EXPECT_EQ(m.probability(k), 0.5);
  }
  EXPECT_EQ(m.stats().bricks, 0u);
}

TYPED_TEST(MapOctree, SetAndGetAcrossBrickBoundariesAndSigns) {
  TypeParam m;
  const int side = TypeParam::kBrickSide;
  // Every cell of a cube straddling the origin, which crosses brick boundaries on every axis.
  std::uint8_t v = 1;
  for (int z = -side - 1; z <= side; ++z) {
    for (int y = -side - 1; y <= side; ++y) {
      for (int x = -side - 1; x <= side; ++x) {
        m.set({x, y, z}, v);
        v = static_cast<std::uint8_t>(v == 255 ? 1 : v + 1);
        if (v == kUnknownCell) ++v;
      }
    }
  }
  v = 1;
  for (int z = -side - 1; z <= side; ++z) {
    for (int y = -side - 1; y <= side; ++y) {
      for (int x = -side - 1; x <= side; ++x) {
        ASSERT_EQ(m.get({x, y, z}), v) << x << " " << y << " " << z;
        v = static_cast<std::uint8_t>(v == 255 ? 1 : v + 1);
        if (v == kUnknownCell) ++v;
      }
    }
  }
  // Outside the cube: still unknown.
  EXPECT_EQ(m.get({side + 1, 0, 0}), kUnknownCell);
  EXPECT_EQ(m.get({0, -side - 2, 0}), kUnknownCell);
  // 4 bricks a side are touched (−2..1 when side ≥ 2).
  const std::uint64_t per_axis = side == 2 ? 4 : 4;
  EXPECT_EQ(m.stats().bricks, per_axis * per_axis * per_axis);
}

TYPED_TEST(MapOctree, NeighboursAcrossTheOriginAreDistinctCells) {
  TypeParam m;
  m.set({-1, 0, 0}, 10);
  m.set({0, 0, 0}, 20);
  m.set({0, -1, 0}, 30);
  m.set({0, 0, -1}, 40);
  EXPECT_EQ(m.get({-1, 0, 0}), 10);
  EXPECT_EQ(m.get({0, 0, 0}), 20);
  EXPECT_EQ(m.get({0, -1, 0}), 30);
  EXPECT_EQ(m.get({0, 0, -1}), 40);
  EXPECT_EQ(m.get({-1, -1, -1}), kUnknownCell);
}

TYPED_TEST(MapOctree, ExtremeKeysGrowTheRootToTheWholeRange) {
  TypeParam m;
  const std::vector<CellKey> keys = {{kMin, kMin, kMin}, {kMax, kMax, kMax}, {kMin, kMax, 0},
                                     {0, 0, 0},          {kMax, kMin, -1},   {-1, -1, kMax}};
  std::uint8_t v = 1;
  for (const CellKey k : keys) m.set(k, v++);
  v = 1;
  for (const CellKey k : keys) EXPECT_EQ(m.get(k), v++);
  EXPECT_EQ(m.stats().root_level, TypeParam::Geometry::kMaxLevel);
  EXPECT_EQ(m.stats().bricks, keys.size());
  // A snapshot reads them too (a fresh descent, no writer cache).
  auto s = m.snapshot();
  v = 1;
  for (const CellKey k : keys) EXPECT_EQ(s.get(k), v++);
}

TYPED_TEST(MapOctree, GrowthKeepsEverythingAlreadyWritten) {
  TypeParam m;
  std::map<std::tuple<int, int, int>, std::uint8_t> expected;
  // Spiral outward, so the root grows many times with content in every octant.
  std::mt19937 rng(7);
  for (int scale = 1; scale < (1 << 26); scale *= 3) {
    for (int i = 0; i < 8; ++i) {
      const CellKey k{(i & 1 ? -1 : 1) * scale + static_cast<int>(rng() % 5),
                      (i & 2 ? -1 : 1) * scale - static_cast<int>(rng() % 5),
                      (i & 4 ? -1 : 1) * scale};
      const auto value = static_cast<std::uint8_t>(rng() % 255);
      if (value == kUnknownCell) continue;
      m.set(k, value);
      expected[{k.x, k.y, k.z}] = value;
    }
    for (const auto& [k, value] : expected) {
      ASSERT_EQ(m.get({std::get<0>(k), std::get<1>(k), std::get<2>(k)}), value);
    }
  }
}

TYPED_TEST(MapOctree, UpdateAppliesTheClampedRule) {
  TypeParam m;
  const CellKey k{3, -4, 5};
  m.update(k, 27);
  EXPECT_EQ(m.get(k), 155);
  for (int i = 0; i < 10; ++i) m.update(k, 27);
  EXPECT_EQ(m.get(k), m.scale().clamp_hi);
  for (int i = 0; i < 40; ++i) m.update(k, -13);
  EXPECT_EQ(m.get(k), m.scale().clamp_lo);
  // A zero delta allocates nothing.
  TypeParam empty;
  empty.update({1, 2, 3}, 0);
  EXPECT_TRUE(empty.empty());
  // Neither does setting unknown where nothing is.
  empty.set({1, 2, 3}, kUnknownCell);
  EXPECT_TRUE(empty.empty());
}

TYPED_TEST(MapOctree, IteratesEveryBrickOnceInBrickOrder) {
  TypeParam m;
  std::mt19937 rng(11);
  std::set<std::tuple<int, int, int>> cells;
  for (int i = 0; i < 2000; ++i) {
    const CellKey k{static_cast<int>(rng() % 200) - 100, static_cast<int>(rng() % 200) - 100,
                    static_cast<int>(rng() % 40) - 20};
    m.set(k, 200);
    cells.insert({k.x, k.y, k.z});
  }
  std::vector<BrickKey> seen;
  std::uint64_t known = 0;
  m.for_each_brick([&](const BrickView<TypeParam::kBrickLog2>& b) {
    seen.push_back(b.key);
    for (int i = 0; i < TypeParam::kBrickCells; ++i) {
      if (b.cells[i] == kUnknownCell) continue;
      ++known;
      const CellKey c = TypeParam::Geometry::cell_at(b.key, i);
      EXPECT_TRUE(cells.contains({c.x, c.y, c.z}));
    }
  });
  EXPECT_EQ(known, cells.size());
  EXPECT_EQ(seen.size(), m.stats().bricks);
  EXPECT_TRUE(std::is_sorted(seen.begin(), seen.end(), brick_order_less));
  for (std::size_t i = 1; i < seen.size(); ++i) EXPECT_TRUE(brick_order_less(seen[i - 1], seen[i]));
  EXPECT_EQ(m.stats(true).known_cells, cells.size());
}

TYPED_TEST(MapOctree, ReadAccessorAgreesWithDescent) {
  TypeParam m;
  std::mt19937 rng(5);
  for (int i = 0; i < 3000; ++i) {
    m.set({static_cast<int>(rng() % 64) - 32, static_cast<int>(rng() % 64) - 32,
           static_cast<int>(rng() % 64) - 32},
          static_cast<std::uint8_t>(rng() % 128));
  }
  auto s = m.snapshot();
  auto acc = s.accessor();
  for (int z = -40; z < 40; z += 1) {
    for (int y = -40; y < 40; y += 3) {
      for (int x = -40; x < 40; x += 1) ASSERT_EQ(acc.get({x, y, z}), s.get({x, y, z}));
    }
  }
  // Random order too: the accessor's common-ancestor climb, including absent subtrees.
  for (int i = 0; i < 20000; ++i) {
    const CellKey k{static_cast<int>(rng() % 400) - 200, static_cast<int>(rng() % 400) - 200,
                    static_cast<int>(rng() % 400) - 200};
    ASSERT_EQ(acc.get(k), s.get(k));
  }
}

TYPED_TEST(MapOctree, ChangedSinceFindsExactlyTheBricksWrittenAfterAVersion) {
  TypeParam m;
  m.set({0, 0, 0}, 1);
  m.set({100, 0, 0}, 1);
  const auto s1 = m.snapshot();
  m.set({100, 1, 0}, 2);   // same brick as (100, 0, 0): changed
  m.set({-500, 7, 3}, 2);  // new brick
  const auto s2 = m.snapshot();
  m.set({0, 0, 1}, 3);
  const auto s3 = m.snapshot();

  const auto changed = [](const auto& snap, std::uint64_t since) {
    std::vector<BrickKey> out;
    snap.for_each_brick_changed_since(
        since, [&](const BrickView<TypeParam::kBrickLog2>& b) { out.push_back(b.key); });
    return out;
  };
  using G = typename TypeParam::Geometry;
  EXPECT_EQ(changed(s3, 0).size(), 3u);
  const auto since1 = changed(s3, s1.version());
  ASSERT_EQ(since1.size(), 3u);
  const auto since2 = changed(s3, s2.version());
  ASSERT_EQ(since2.size(), 1u);
  EXPECT_EQ(since2[0], G::brick_of({0, 0, 1}));
  EXPECT_TRUE(changed(s3, s3.version()).empty());
  // The older snapshot does not see later changes.
  EXPECT_TRUE(changed(s1, s1.version()).empty());
  const auto s2_since1 = changed(s2, s1.version());
  EXPECT_EQ(s2_since1.size(), 2u);
  EXPECT_LT(s1.version(), s2.version());
  EXPECT_LT(s2.version(), s3.version());
}

TEST(MapOctreeGeometry, BrickOrderIsAStrictWeakOrderMatchingTraversal) {
  EXPECT_TRUE(brick_order_less({0, 0, 0}, {1, 0, 0}));
  EXPECT_TRUE(brick_order_less({1, 0, 0}, {0, 1, 0}));
  EXPECT_TRUE(brick_order_less({1, 1, 0}, {0, 0, 1}));
  EXPECT_TRUE(brick_order_less({5, 5, 5}, {-1, 0, 0}));  // non-negative first
  EXPECT_FALSE(brick_order_less({3, 3, 3}, {3, 3, 3}));
  std::mt19937 rng(3);
  for (int i = 0; i < 10000; ++i) {
    const BrickKey a{static_cast<int>(rng()), static_cast<int>(rng() % 9) - 4,
                     static_cast<int>(rng() % 9) - 4};
    const BrickKey b{static_cast<int>(rng() % 9) - 4, static_cast<int>(rng()),
                     static_cast<int>(rng() % 9) - 4};
    EXPECT_FALSE(brick_order_less(a, b) && brick_order_less(b, a));
    if (!(a == b)) {
      EXPECT_TRUE(brick_order_less(a, b) || brick_order_less(b, a));
    }
  }
}

TEST(MapOctreeGeometry, CellOfRefusesWhatIsNotAKey) {
  EXPECT_EQ(cell_of({0.05, -0.05, 0.0}, 0.1), (CellKey{0, -1, 0}));
  EXPECT_EQ(cell_of({-0.1, 0.1, 0.19999}, 0.1), (CellKey{-1, 1, 1}));
  EXPECT_FALSE(cell_of({std::nan(""), 0, 0}, 0.1));
  EXPECT_FALSE(cell_of({0, std::numeric_limits<double>::infinity(), 0}, 0.1));
  EXPECT_FALSE(cell_of({0, 0, 3e8}, 0.1));
  EXPECT_TRUE(cell_of({0, 0, 2e8}, 0.1));
  const CellKey k{-7, 12, 0};
  const auto c = center_of(k, 0.1);
  EXPECT_EQ(cell_of(c, 0.1), k);
}

}  // namespace
}  // namespace cavemap::mapping
