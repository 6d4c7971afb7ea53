#pragma once
// The accuracy measure (accuracy.hpp) applied to a cavemap map: every occupied cell's centre.
// "Occupied" is OctoMap's default reading of a cell: probability above 0.5 (a cell value above
// 128, the unknown value; log_odds.hpp). docs/accuracy.md explains the choice.

#include <cstdint>
#include <string>
#include <vector>

#include <tl/expected.hpp>

#include "cavemap/mapping/log_odds.hpp"
#include "cavemap/mapping/octree_map.hpp"
#include "cavemap/sim/world/accuracy.hpp"

namespace cavemap::sim::world {

inline constexpr std::uint8_t kOccupiedAbove = mapping::kUnknownCell;

// `visibility`: per truth sample, its visible sets (SurfaceVisibility::flags()), for the
// in-plane and fan coverage; null for the whole-world coverage only.
[[nodiscard]] tl::expected<AccuracyReport, std::string> map_accuracy(
    const TruthSurface& truth, const mapping::OctreeMap& map,
    const std::vector<std::uint8_t>* visibility = nullptr,
    std::uint8_t occupied_above = kOccupiedAbove);

}  // namespace cavemap::sim::world
