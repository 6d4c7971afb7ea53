#include "cavemap/mapping/map_params_json.hpp"

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "cavemap/mapping/octree_map.hpp"

namespace cavemap::mapping {

std::string lineage_string(std::uint64_t lineage) {
  return fmt::format("{:016x}", lineage);
}

nlohmann::json map_params_json(const MapParams& p) {
  nlohmann::json anchor = nullptr;
  if (p.anchor) {
    anchor = {{"lat_deg", p.anchor->lat_deg},
              {"lon_deg", p.anchor->lon_deg},
              {"height_m", p.anchor->height_m}};
  }
  return {{"resolution_m", p.resolution_m},
          {"brick_side", MapSnapshot::Geometry::kSide},
          {"log_odds_step", p.scale.step},
          {"clamp_low", p.scale.clamp_lo},
          {"clamp_high", p.scale.clamp_hi},
          {"unknown", kUnknownCell},
          {"anchor", anchor}};
}

}  // namespace cavemap::mapping
