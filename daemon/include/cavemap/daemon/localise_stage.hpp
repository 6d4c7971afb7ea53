#pragma once
// cavemapd's live localisation (docs/localisation.md, "Live, in cavemapd"), when
// localise.live.enabled: between the pose estimator and the ray road, every placed ray goes
// through the particle filter on its own thread (LiveLocaliser) and reaches the road corrected,
// so the map, /map/rays and everything built from them are the corrected rays'. The corrected
// state goes on /pose/corrected beside /pose, and STATUS's "localise" section says what the
// filter does: its particles, the correction and its spread, how far it is behind.
//
// Started after the ray road and stopped before it (the pose estimator, stopped first, hands
// over its last rays; stop() delivers every one to the road).

#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "cavemap/daemon/component.hpp"
#include "cavemap/daemon/live_localiser.hpp"
#include "cavemap/mapping/pose/pose_pipeline.hpp"

namespace cavemap::mapping {
class SonarModel;
}

namespace cavemap::daemon {

class AcquisitionLog;
class MapWorker;
class PoseTrackWriter;
class RayRoad;

class LocaliseStage final : public Component {
 public:
  // `map` may be null (map.enabled false: the particles' maps start empty).
  LocaliseStage(AppContext& context, const MapWorker* map, RayRoad& road, AcquisitionLog& log,
                const mapping::pose::PosePipeline& pose);
  ~LocaliseStage() override;

  [[nodiscard]] std::string_view name() const override { return "localise"; }
  void start() override;
  void stop() override;
  [[nodiscard]] std::optional<nlohmann::json> status() const override;
  [[nodiscard]] std::string status_line() const override;

  // A ray the pose estimator placed with `state` (on the event loop).
  void on_ray(const mapping::PlacedRay& ray, const mapping::pose::RovState& state);
  // Told each corrected ray with its corrected state, before the road gets it (the live
  // viewer's ROV and beam). On the event loop; must not block.
  using Listener =
      std::function<void(const mapping::PlacedRay& ray, const mapping::pose::RovState& state)>;
  void add_listener(Listener listener) { listeners_.push_back(std::move(listener)); }
  // `estimated` corrected by the latest correction (itself until the first ray went through):
  // the NMEA output's position.
  [[nodiscard]] mapping::pose::RovState corrected_now(
      const mapping::pose::RovState& estimated) const;

 private:
  void deliver(LocalisedRay&& ray);

  AppContext& context_;
  RayRoad& road_;
  const mapping::pose::PosePipeline& pose_;
  std::unique_ptr<PoseTrackWriter> track_;
  // The particles' sensor model, used on the filter's thread only: before live_, which joins
  // that thread, so that it outlives it.
  std::unique_ptr<mapping::SonarModel> particle_model_;
  std::unique_ptr<LiveLocaliser> live_;
  std::optional<mapping::localise::LocaliserEstimate> last_;  // the last ray delivered's
  std::vector<Listener> listeners_;
  std::size_t configured_particles_ = 0;
};

}  // namespace cavemap::daemon
