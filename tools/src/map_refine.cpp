#include "map_refine.hpp"

namespace cavemap::tools {

mapping::OctreeMap& refine_pass(const mapping::MapConfig& config, mapping::MapBuilder& first,
                                const std::vector<mapping::PlacedRay>& rays,
                                std::optional<mapping::MapBuilder>& refined) {
  refined.emplace(config);
  if (first.map().params().anchor) refined->map().set_anchor(first.map().params().anchor);
  const mapping::OctreeMap& first_pass = first.finish();
  refined->judge_against(&first_pass);
  for (const mapping::PlacedRay& ray : rays) refined->add(ray);
  return refined->finish();
}

}  // namespace cavemap::tools
