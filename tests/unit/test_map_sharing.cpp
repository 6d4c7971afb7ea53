// Copy-on-write sharing: O(1) copies, and two maps never seeing each other's writes, checked
// against a reference model through chains of copies, snapshots, thaws, moves and deletions.
#include <chrono>
#include <map>
#include <memory>
#include <optional>
#include <random>
#include <tuple>
#include <vector>

#include <gtest/gtest.h>

#include "cavemap/mapping/octree_map.hpp"

namespace cavemap::mapping {
namespace {

using Key = std::tuple<int, int, int>;
using Model = std::map<Key, std::uint8_t>;

CellKey to_cell(const Key& k) {
  return {std::get<0>(k), std::get<1>(k), std::get<2>(k)};
}

template <class M>
void expect_matches(const M& map, const Model& model, const std::vector<Key>& probes,
                    const char* what, int step) {
  for (const Key& k : probes) {
    const auto it = model.find(k);
    const std::uint8_t want = it == model.end() ? kUnknownCell : it->second;
    ASSERT_EQ(map.get(to_cell(k)), want)
        << what << " at step " << step << ", cell " << std::get<0>(k) << " " << std::get<1>(k)
        << " " << std::get<2>(k);
  }
}

std::int64_t live_bytes() {
  return octree_detail::live_counters().bytes.load();
}

TEST(MapSharing, CopyIsIsolatedBothWays) {
  const std::int64_t before = live_bytes();
  {
    OctreeMap a;
    for (int i = 0; i < 100; ++i) a.set({i, 0, 0}, 200);
    OctreeMap b = a;       // O(1)
    a.set({5, 0, 0}, 10);  // the writer's cached path was shared: must copy
    b.set({6, 0, 0}, 20);
    EXPECT_EQ(a.get({5, 0, 0}), 10);
    EXPECT_EQ(b.get({5, 0, 0}), 200);
    EXPECT_EQ(a.get({6, 0, 0}), 200);
    EXPECT_EQ(b.get({6, 0, 0}), 20);
    // Unwritten parts stay shared: far fewer bricks exist than two full maps would need.
    EXPECT_EQ(a.stats().bricks, b.stats().bricks);
  }
  EXPECT_EQ(live_bytes(), before);  // nothing leaked
}

TEST(MapSharing, SnapshotNeverChangesAndSeesNoLaterWrite) {
  OctreeMap m;
  m.set({1, 2, 3}, 50);
  const MapSnapshot s = m.snapshot();
  m.set({1, 2, 3}, 60);  // same brick, cached for writing before the snapshot
  m.set({1, 2, 4}, 70);
  m.set({-900, 2, 4}, 80);  // a new brick, a new root child
  EXPECT_EQ(s.get({1, 2, 3}), 50);
  EXPECT_EQ(s.get({1, 2, 4}), kUnknownCell);
  EXPECT_EQ(s.get({-900, 2, 4}), kUnknownCell);
  EXPECT_EQ(m.get({1, 2, 3}), 60);
  // Thawing a snapshot gives a writable map that does not write into the snapshot or the map.
  OctreeMap t(s);
  t.set({1, 2, 3}, 90);
  EXPECT_EQ(t.get({1, 2, 3}), 90);
  EXPECT_EQ(s.get({1, 2, 3}), 50);
  EXPECT_EQ(m.get({1, 2, 3}), 60);
  EXPECT_GT(t.version(), s.version());
}

TEST(MapSharing, CopyTimeDoesNotDependOnSize) {
  OctreeMap big;
  for (int z = 0; z < 64; ++z) {
    for (int y = 0; y < 64; ++y) {
      for (int x = 0; x < 256; ++x) big.update({x, y, z}, 5);
    }
  }
  ASSERT_GT(big.stats().bricks, 1000u);
  const auto bytes_before = live_bytes();
  std::vector<OctreeMap> copies;
  copies.reserve(1000);
  for (int i = 0; i < 1000; ++i) copies.push_back(big);
  // A thousand copies allocate nothing.
  EXPECT_EQ(live_bytes(), bytes_before);
  // And a write to one copies only its path: one brick and the inner nodes above it.
  copies[500].update({3, 3, 3}, 1);
  const auto grown = live_bytes() - bytes_before;
  EXPECT_LE(grown, static_cast<std::int64_t>(sizeof(octree_detail::Brick<kDefaultBrickLog2>) +
                                             32 * sizeof(octree_detail::Inner)));
  EXPECT_EQ(big.get({3, 3, 3}), copies[0].get({3, 3, 3}));
  EXPECT_NE(big.get({3, 3, 3}), copies[500].get({3, 3, 3}));
}

// The hard one: random operations on many maps and snapshots against a reference model.
template <int Log2B>
void random_operations(unsigned seed) {
  using Map = BasicOctreeMap<Log2B>;
  using Snap = BasicMapSnapshot<Log2B>;
  const std::int64_t before = live_bytes();
  {
    std::mt19937 rng(seed);
    struct Slot {
      std::optional<Map> map;
      Model model;
    };
    struct SnapSlot {
      std::optional<Snap> snap;
      Model model;
    };
    std::vector<Slot> maps(12);
    std::vector<SnapSlot> snaps(6);
    maps[0].map.emplace();
    const auto random_key = [&]() -> Key {
      // Mostly clustered (shared bricks, cache hits), sometimes far away (new root children).
      if (rng() % 16 == 0) {
        return {static_cast<int>(rng() % 200000) - 100000, static_cast<int>(rng() % 7) - 3,
                -static_cast<int>(rng() % 100000)};
      }
      return {static_cast<int>(rng() % 48) - 24, static_cast<int>(rng() % 48) - 24,
              static_cast<int>(rng() % 12) - 6};
    };
    std::vector<Key> probes;
    for (int i = 0; i < 400; ++i) probes.push_back(random_key());
    const auto pick = [&](auto& v) -> std::size_t { return rng() % v.size(); };

    for (int step = 0; step < 20000; ++step) {
      const auto op = rng() % 100;
      Slot& s = maps[pick(maps)];
      if (op < 70) {  // writes: bursts in one map, like a ping
        if (!s.map) continue;
        const int burst = 1 + static_cast<int>(rng() % 20);
        Key k = random_key();
        for (int b = 0; b < burst; ++b) {
          std::get<0>(k) += static_cast<int>(rng() % 3) - 1;
          if (rng() % 2) {
            const auto v = static_cast<std::uint8_t>(rng() % 256);
            s.map->set(to_cell(k), v);
            if (v == kUnknownCell && !s.model.contains(k)) continue;
            s.model[k] = v;
          } else {
            const int d = static_cast<int>(rng() % 61) - 30;
            const auto it = s.model.find(k);
            const std::uint8_t old = it == s.model.end() ? kUnknownCell : it->second;
            s.map->update(to_cell(k), d);
            if (d != 0) s.model[k] = s.map->scale().apply(old, d);
          }
          if (probes.size() < 4000) probes.push_back(k);
        }
      } else if (op < 80) {  // copy into another slot (copy construction)
        Slot& dst = maps[pick(maps)];
        if (!s.map || &dst == &s) continue;
        dst.map.emplace(*s.map);
        dst.model = s.model;
      } else if (op < 84) {  // copy assignment over an existing map
        Slot& dst = maps[pick(maps)];
        if (!s.map || !dst.map || &dst == &s) continue;
        *dst.map = *s.map;
        dst.model = s.model;
      } else if (op < 88) {  // delete
        s.map.reset();
        s.model.clear();
      } else if (op < 92) {  // snapshot
        if (!s.map) continue;
        SnapSlot& ss = snaps[pick(snaps)];
        ss.snap.emplace(s.map->snapshot());
        ss.model = s.model;
      } else if (op < 95) {  // thaw a snapshot into a map
        SnapSlot& ss = snaps[pick(snaps)];
        if (!ss.snap) continue;
        s.map.emplace(*ss.snap);
        s.model = ss.model;
      } else if (op < 97) {  // move
        Slot& dst = maps[pick(maps)];
        if (!s.map || &dst == &s) continue;
        dst.map = std::move(*s.map);
        dst.model = std::move(s.model);
        s.map.reset();
        s.model.clear();
      } else if (op < 98) {  // clear
        if (!s.map) continue;
        s.map->clear();
        s.model.clear();
      } else {  // drop a snapshot
        snaps[pick(snaps)].snap.reset();
      }
      if (step % 997 == 0 || step == 19999) {
        for (const Slot& m : maps) {
          if (m.map) expect_matches(*m.map, m.model, probes, "map", step);
          if (::testing::Test::HasFatalFailure()) return;
        }
        for (const SnapSlot& m : snaps) {
          if (m.snap) expect_matches(*m.snap, m.model, probes, "snapshot", step);
          if (::testing::Test::HasFatalFailure()) return;
        }
      }
    }
  }
  EXPECT_EQ(live_bytes(), before) << "nodes leaked or freed twice";
}

TEST(MapSharing, RandomOperationsMatchAReferenceModel8) {
  for (unsigned seed = 1; seed <= 4; ++seed) random_operations<3>(seed);
}
TEST(MapSharing, RandomOperationsMatchAReferenceModel16) {
  for (unsigned seed = 11; seed <= 13; ++seed) random_operations<4>(seed);
}
TEST(MapSharing, RandomOperationsMatchAReferenceModelTinyBricks) {
  // 2³ bricks: deep trees, many brick boundaries, the common-ancestor climb at every step.
  for (unsigned seed = 21; seed <= 23; ++seed) random_operations<1>(seed);
}

TEST(MapSharing, LongChainsOfCopies) {
  // Each generation copies the last and writes one cell; every generation keeps its own view.
  std::vector<OctreeMap> chain;
  chain.emplace_back();
  for (int g = 1; g <= 300; ++g) {
    chain.push_back(chain.back());
    chain.back().set({g % 17, g / 17, 0}, static_cast<std::uint8_t>(g % 127));
  }
  for (int g = 1; g <= 300; ++g) {
    for (int h = 1; h <= 300; h += 7) {
      const std::uint8_t want = h <= g ? static_cast<std::uint8_t>(h % 127) : kUnknownCell;
      ASSERT_EQ(chain[static_cast<std::size_t>(g)].get({h % 17, h / 17, 0}), want) << g << " " << h;
    }
  }
  // Delete every other generation: the survivors are untouched.
  for (std::size_t g = 1; g < chain.size(); g += 2) chain[g].clear();
  for (std::size_t g = 2; g < chain.size(); g += 2) {
    const int gi = static_cast<int>(g);
    EXPECT_EQ(chain[g].get({gi % 17, gi / 17, 0}), static_cast<std::uint8_t>(gi % 127));
  }
}

}  // namespace
}  // namespace cavemap::mapping
