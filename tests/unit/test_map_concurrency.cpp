// Snapshots read on other threads while the single writer goes on (run under ThreadSanitizer by
// `./setup.sh tsan`): every snapshot is internally consistent, stays unchanged for as long as it
// is held, and may be released, or thawed and written, on the reader's thread.
#include <array>
#include <atomic>
#include <chrono>
#include <cstdint>
#include <functional>
#include <random>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

#include "cavemap/mapping/beam_model.hpp"
#include "cavemap/mapping/octree_map.hpp"
#include "cavemap/mapping/snapshot_slot.hpp"
#include "map_workload.hpp"

namespace cavemap::mapping {
namespace {

struct Published {
  MapSnapshot snapshot;
  std::uint64_t batch;
};

// The value every probe cell holds after batch b (never unknown).
std::uint8_t value_of(std::uint64_t b) {
  const auto v = static_cast<std::uint8_t>(1 + b % 250);
  return v >= kUnknownCell ? static_cast<std::uint8_t>(v + 1) : v;
}

std::vector<CellKey> probe_cells() {
  // Spread over many bricks, both signs, and a cluster inside one brick.
  std::vector<CellKey> cells;
  for (int i = -8; i < 8; ++i) {
    cells.push_back({i * 37, -i * 11, i * 5});
    cells.push_back({i, 1, 2});
  }
  return cells;
}

bool consistent(const MapSnapshot& s, std::uint64_t batch, const std::vector<CellKey>& cells) {
  const std::uint8_t want = value_of(batch);
  auto acc = s.accessor();
  for (const CellKey k : cells) {
    if (s.get(k) != want || acc.get(k) != want) return false;
  }
  return true;
}

// Yields until `ready()` holds or 10 s pass: a writer waiting for its readers to have run.
void wait_until(const std::function<bool()>& ready) {
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(10);
  while (!ready() && std::chrono::steady_clock::now() < deadline) std::this_thread::yield();
}

TEST(MapConcurrency, SnapshotsStayConsistentWhileTheWriterGoesOn) {
  const auto cells = probe_cells();
  SnapshotSlot<Published> slot;
  std::atomic<bool> done{false};
  std::array<std::atomic<std::uint64_t>, 2> checks{};
  std::atomic<int> failures{0};
  constexpr std::uint64_t kBatches = 400;

  std::thread writer([&] {
    OctreeMap map;
    std::mt19937 rng(3);
    for (std::uint64_t b = 1; b <= kBatches; ++b) {
      // Halfway, until both readers have checked a snapshot (10 s at most): the threads did
      // overlap, whatever the scheduler did, and the counts asserted below prove it.
      if (b == kBatches / 2) wait_until([&] { return checks[0] > 0 && checks[1] > 0; });
      for (const CellKey k : cells) map.set(k, value_of(b));
      // Structural churn around the probes (never on them: z from 50 up, the probes' below 40):
      // new bricks, and far bricks that grow the root.
      for (int i = 0; i < 200; ++i) {
        const int far = (b % 50 == 0 && i == 0) ? static_cast<int>(b) * 100000 : 0;
        map.update({static_cast<int>(rng() % 300) - 150 + far, static_cast<int>(rng() % 300) - 150,
                    50 + static_cast<int>(rng() % 30)},
                   static_cast<int>(rng() % 21) - 10);
      }
      slot.publish(Published{map.snapshot(), b});
    }
    // The writer's own map never saw a reader's write.
    for (const CellKey k : cells) {
      if (map.get(k) != value_of(kBatches)) failures.fetch_add(1);
    }
    done = true;
  });

  const auto reader = [&](unsigned seed, std::atomic<std::uint64_t>& my_checks) {
    std::mt19937 rng(seed);
    std::vector<std::shared_ptr<const Published>> kept;
    while (!done.load()) {
      auto p = slot.latest();
      if (!p) continue;
      if (!consistent(p->snapshot, p->batch, cells)) failures.fetch_add(1);
      // Walk it whole, as an exporter would.
      std::uint64_t bricks = 0;
      p->snapshot.for_each_brick([&](const BrickView<kDefaultBrickLog2>&) { ++bricks; });
      if (bricks != p->snapshot.stats().bricks) failures.fetch_add(1);
      // Keep some for later: held snapshots never change.
      if (rng() % 8 == 0) kept.push_back(p);
      if (kept.size() > 6) kept.erase(kept.begin() + static_cast<long>(rng() % kept.size()));
      for (const auto& old : kept) {
        if (!consistent(old->snapshot, old->batch, cells)) failures.fetch_add(1);
      }
      // Thaw one and write to it on this thread: the writer must never see it.
      if (rng() % 16 == 0) {
        OctreeMap mine(p->snapshot);
        for (const CellKey k : cells) mine.set(k, 255);
        if (!consistent(p->snapshot, p->batch, cells)) failures.fetch_add(1);
      }
      my_checks.fetch_add(1);
    }
    // Dropping `kept` here releases the last references on this thread.
  };
  std::thread r1(reader, 11u, std::ref(checks[0])), r2(reader, 12u, std::ref(checks[1]));
  writer.join();
  r1.join();
  r2.join();
  EXPECT_EQ(failures.load(), 0);
  EXPECT_GT(checks[0].load(), 0u) << "the first reader never read while the writer wrote";
  EXPECT_GT(checks[1].load(), 0u) << "the second reader never read while the writer wrote";
}

TEST(MapConcurrency, IntegratingWhileReadersExport) {
  // The daemon's shape: rays integrated through the beam model, snapshots published every few
  // rays, readers counting cells. Counts only grow with the version, never tear.
  test::SurveyOptions o;
  o.stations = 2;
  o.pings_per_sweep = 50;
  const auto survey = test::make_survey(o);
  const BeamModel model(BeamModelParams{}, LogOddsScale{}, 0.1);
  SnapshotSlot<MapSnapshot> slot;
  std::atomic<bool> done{false};
  std::atomic<int> failures{0};
  std::atomic<std::uint64_t> reads{0};
  std::size_t rays = 0;
  for (const auto& sweep : survey) rays += sweep.rays.size();
  std::thread writer([&] {
    OctreeMap map;
    std::size_t n = 0;
    for (const auto& sweep : survey) {
      for (const auto& ray : sweep.rays) {
        model.integrate_into(ray, map);
        if (++n % 5 == 0) slot.publish(map.snapshot());
        // Halfway, until the reader has read a snapshot (10 s at most): see above.
        if (n == rays / 2) wait_until([&] { return reads > 0; });
      }
    }
    slot.publish(map.snapshot());
    done = true;
  });
  std::thread reader([&] {
    std::uint64_t last_version = 0;
    while (!done.load()) {
      const auto s = slot.latest();
      if (!s) continue;
      if (s->version() < last_version) failures.fetch_add(1);
      last_version = s->version();
      const auto a = s->stats(true);
      const auto b = s->stats(true);
      if (a.known_cells != b.known_cells || a.bricks != b.bricks) failures.fetch_add(1);
      reads.fetch_add(1);
    }
  });
  writer.join();
  reader.join();
  EXPECT_EQ(failures.load(), 0);
  EXPECT_GT(reads.load(), 0u) << "the reader never read while the writer wrote";
  EXPECT_GT(slot.latest()->stats().bricks, 10u);
}

}  // namespace
}  // namespace cavemap::mapping
