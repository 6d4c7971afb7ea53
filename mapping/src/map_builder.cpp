#include "cavemap/mapping/map_builder.hpp"

namespace cavemap::mapping {

MapBuilder::MapBuilder(const MapConfig& config, std::unique_ptr<RaySource> source)
    : map_(config.map_params()),
      model_(config.beam, map_.scale(), map_.resolution()),
      source_(source ? std::move(source)
                     : std::make_unique<FixedPoseRaySource>(config.fixed_pose)) {}

MapBuilder::MapBuilder(const MapConfig& config, OctreeMap map)
    : map_(std::move(map)),
      model_(config.beam, map_.scale(), map_.resolution()),
      source_(std::make_unique<FixedPoseRaySource>(config.fixed_pose)) {}

void MapBuilder::add(const PlacedRay& ray) {
  ++stats_.rays;
  if (!model_.accepts(ray)) {
    ++stats_.rays_refused;
    return;
  }
  stats_.cell_updates += prior_ != nullptr ? model_.integrate_into(ray, *prior_, map_)
                                           : model_.integrate_into(ray, map_);
}

void MapBuilder::on_record(std::string_view device, const protocol::Record& record) {
  ++stats_.records;
  source_->on_record(device, record, [this](PlacedRay&& ray) { add(ray); });
}

OctreeMap& MapBuilder::finish() {
  source_->flush([this](PlacedRay&& ray) { add(ray); });
  return map_;
}

}  // namespace cavemap::mapping
