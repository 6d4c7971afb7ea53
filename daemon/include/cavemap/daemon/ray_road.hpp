#pragma once
// The one road from a placed sonar ray to the map (docs/map.md, "The ray road"):
//
//   placement (the pose estimator, or map.fixed_pose when pose.enabled is false)
//     -> with localise.live.enabled, the localisation filter (localise_stage.hpp)
//     -> reading: the echo detector reads the ping (the fan model's front end), and the wall's
//        slope against the previous ping is measured (ping_reader.hpp), once, here
//     -> the acquisition log's /map/rays channel (every ray, with its reading)
//     -> listeners (the live viewer's beam)
//     -> MapWorker::submit
//
// and the local frame's origin likewise: /map/anchor, then MapWorker::set_anchor. Because every
// ray the map integrates is logged first, with what the detector read, `cavemap map LOG...`
// rebuilds the live map from its own /map/rays bit for bit, whatever the detector had learnt.
//
// With pose.enabled the pose component places the rays and hands them here (on_ray); without
// it this component subscribes to the bus itself and places each ping at map.fixed_pose.
// Everything runs on the event-loop thread and never blocks (the worker's queue drops when full).

#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <spdlog/logger.h>

#include "cavemap/daemon/component.hpp"
#include "cavemap/mapping/map_file.hpp"
#include "cavemap/mapping/ping_reader.hpp"
#include "cavemap/mapping/placed_ray.hpp"
#include "cavemap/mapping/ray_source.hpp"

namespace cavemap::daemon {

class AcquisitionLog;
class MapWorker;

class RayRoad final : public Component {
 public:
  using Listener = std::function<void(const mapping::PlacedRay&)>;

  // `map` may be null (map.enabled false: rays are still read and logged); `fixed_source`
  // non-null makes this component the placement too (it then listens to the bus).
  RayRoad(AppContext& context, MapWorker* map, AcquisitionLog& log,
          std::unique_ptr<mapping::RaySource> fixed_source);
  ~RayRoad() override;

  [[nodiscard]] std::string_view name() const override { return "rays"; }
  void start() override;
  void stop() override;
  [[nodiscard]] std::optional<nlohmann::json> status() const override;

  // A placed ray: read, logged, shown, integrated.
  void on_ray(mapping::PlacedRay ray);
  // The local frame's origin: logged, and given to the map.
  void on_anchor(const mapping::GeoAnchor& anchor);
  // Told every ray after it was read (on the event loop; must not block).
  void add_listener(Listener listener) { listeners_.push_back(std::move(listener)); }

 private:
  AppContext& context_;
  MapWorker* map_;
  AcquisitionLog& log_;
  std::unique_ptr<mapping::RaySource> fixed_source_;
  std::optional<mapping::PingReader> reader_;  // when the map's model is the fan model
  std::vector<Listener> listeners_;
  std::shared_ptr<spdlog::logger> logger_;
  std::optional<std::uint64_t> subscription_;
  std::uint64_t rays_ = 0;
  std::uint64_t with_return_ = 0;
  std::uint64_t learning_ = 0;
  std::uint64_t blocked_ = 0;
  std::uint64_t rejected_ = 0;
};

}  // namespace cavemap::daemon
