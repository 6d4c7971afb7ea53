#pragma once
// The second pass of `cavemap map --refine` (docs/map.md, "Refinement"): the same rays a second
// time into a fresh map, each judged against the first pass's finished map. For the logged rays
// and for the rays `--localise` re-placed alike.

#include <optional>
#include <vector>

#include "cavemap/mapping/map_builder.hpp"
#include "cavemap/mapping/map_config.hpp"
#include "cavemap/mapping/placed_ray.hpp"

namespace cavemap::tools {

// Finishes `first`, builds the second pass into `refined` and returns its finished map.
mapping::OctreeMap& refine_pass(const mapping::MapConfig& config, mapping::MapBuilder& first,
                                const std::vector<mapping::PlacedRay>& rays,
                                std::optional<mapping::MapBuilder>& refined);

}  // namespace cavemap::tools
