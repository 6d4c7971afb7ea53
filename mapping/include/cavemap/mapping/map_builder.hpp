#pragma once
// The map pipeline without the daemon: records in, through a RaySource and the beam model, into
// one map. `cavemap map` builds maps offline with it, from the same settings (the `map` section
// of cavemapd.json) and the same code path the map worker integrates with, so an offline map of a
// recording equals the live one (given the same rays in the same order).

#include <cstdint>
#include <memory>
#include <string_view>

#include "cavemap/mapping/map_config.hpp"
#include "cavemap/mapping/octree_map.hpp"
#include "cavemap/mapping/ray_source.hpp"
#include "cavemap/mapping/sonar_model.hpp"

namespace cavemap::mapping {

struct MapBuilderStats {
  std::uint64_t records = 0;
  std::uint64_t rays = 0;          // placed by the source
  std::uint64_t rays_refused = 0;  // impossible geometry, refused by the beam model
  std::uint64_t cell_updates = 0;
};

class MapBuilder {
 public:
  // `source` null: a FixedPoseRaySource at config.fixed_pose.
  explicit MapBuilder(const MapConfig& config, std::unique_ptr<RaySource> source = nullptr);
  // Integrating into `map` (a map continued from its save): rays only, through add().
  MapBuilder(const MapConfig& config, OctreeMap map);

  void on_record(std::string_view device, const protocol::Record& record);
  void add(const PlacedRay& ray);
  // Judge every ray from now on against `prior` (kept by reference, it must outlive the
  // builder) instead of the map being built: a refinement pass over a survey, judged against the
  // first pass's finished map (`cavemap map --refine`, docs/map.md).
  void judge_against(const OctreeMap* prior) { prior_ = prior; }
  // Flushes the source (rays it still held) and returns the map.
  OctreeMap& finish();

  [[nodiscard]] const MapBuilderStats& stats() const { return stats_; }
  [[nodiscard]] std::uint64_t rays_rejected() const { return source_->rejected(); }
  [[nodiscard]] OctreeMap& map() { return map_; }

 private:
  OctreeMap map_;
  SonarModel model_;
  const OctreeMap* prior_ = nullptr;
  std::unique_ptr<RaySource> source_;
  MapBuilderStats stats_;
};

}  // namespace cavemap::mapping
