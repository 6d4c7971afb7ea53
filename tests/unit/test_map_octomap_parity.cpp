// Parity with OctoMap (Bonxai's lesson, docs/method.md, "Parity with OctoMap": small cells and
// counters need a regression test against OctoMap). The same cell updates, as OctoMap log-odds with
// the same clamps, must give the same value in every cell, and OctoMap must have no cell cavemap
// lacks.
#include <cmath>

#include <gtest/gtest.h>
#include <octomap/OcTree.h>

#include "cavemap/mapping/beam_model.hpp"
#include "cavemap/mapping/octree_map.hpp"
#include "map_workload.hpp"

namespace cavemap::mapping {
namespace {

TEST(MapOctomapParity, SameUpdatesSameCells) {
  test::SurveyOptions o;
  o.stations = 2;
  o.pings_per_sweep = 60;
  const auto survey = test::make_survey(o);
  OctreeMap ours;
  const BeamModel model(BeamModelParams{}, ours.scale(), ours.resolution());
  octomap::OcTree theirs(ours.resolution());
  theirs.setClampingThresMin(ours.scale().probability(ours.scale().clamp_lo));
  theirs.setClampingThresMax(ours.scale().probability(ours.scale().clamp_hi));
  const auto step = static_cast<float>(ours.scale().step);  // 1/32: exact in float
  std::uint64_t updates = 0;
  for (const auto& sweep : survey) {
    for (const auto& ray : sweep.rays) {
      model.integrate(ray, [&](CellKey k, int d) {
        ours.update(k, d);
        theirs.updateNode(octomap::OcTreeKey(static_cast<octomap::key_type>(k.x + 32768),
                                             static_cast<octomap::key_type>(k.y + 32768),
                                             static_cast<octomap::key_type>(k.z + 32768)),
                          static_cast<float>(d) * step, /*lazy_eval=*/true);
        ++updates;
      });
    }
  }
  theirs.updateInnerOccupancy();
  ASSERT_GT(updates, 10000u);
  std::uint64_t leaves = 0, differ = 0;
  for (auto it = theirs.begin_leafs(); it != theirs.end_leafs(); ++it) {
    ++leaves;
    ASSERT_EQ(it.getDepth(), 16u);  // never pruned: one leaf per touched cell
    const octomap::OcTreeKey k = it.getKey();
    const CellKey c{static_cast<int>(k[0]) - 32768, static_cast<int>(k[1]) - 32768,
                    static_cast<int>(k[2]) - 32768};
    const double l = (static_cast<int>(ours.get(c)) - 128) * ours.scale().step;
    if (std::abs(l - static_cast<double>(it->getLogOdds())) > 1e-4) ++differ;
  }
  EXPECT_EQ(differ, 0u);
  // Every cell cavemap knows, OctoMap has (cells back at exactly 0.5 aside).
  EXPECT_GE(leaves, ours.stats(true).known_cells);
}

}  // namespace
}  // namespace cavemap::mapping
