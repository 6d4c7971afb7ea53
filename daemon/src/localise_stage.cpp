#include "cavemap/daemon/localise_stage.hpp"

#include <cmath>
#include <utility>

#include <fmt/format.h>
#include <boost/asio/io_context.hpp>
#include <boost/asio/post.hpp>

#include "cavemap/daemon/config.hpp"
#include "cavemap/daemon/map_worker.hpp"
#include "cavemap/daemon/ray_road.hpp"
#include "cavemap/mapping/localise/pose_offset.hpp"
#include "cavemap/mapping/sonar_model.hpp"
#include "cavemap/protocol/acqlog/channel_layout.hpp"
#include "pose_track_log.hpp"

namespace cavemap::daemon {

namespace loc = mapping::localise;

LocaliseStage::LocaliseStage(AppContext& context, const MapWorker* map, RayRoad& road,
                             AcquisitionLog& log, const mapping::pose::PosePipeline& pose)
    : context_(context),
      road_(road),
      pose_(pose),
      track_(std::make_unique<PoseTrackWriter>(log, protocol::acqlog::kCorrectedPoseTopic)) {
  loc::LocaliseConfig config = context.config.localise;
  // The filter reads rays as the map's sensor model reads them (docs/localisation.md).
  loc::follow_sensor_model(config.likelihood, context.config.map.beam);
  // The particles continue the map the worker continues, at its resolution.
  const mapping::MapSnapshot start =
      map != nullptr ? map->loaded_map()
                     : mapping::OctreeMap(context.config.map.map_params()).snapshot();
  const mapping::MapParams params = start.params();
  particle_model_ = std::make_unique<mapping::SonarModel>(context.config.map.beam, params.scale,
                                                          params.resolution_m);
  mapping::SonarModel* model = particle_model_.get();
  auto filter = std::make_unique<loc::Localiser>(
      config,
      [model](const mapping::PlacedRay& ray, mapping::OctreeMap& m) {
        return model->accepts(ray) ? model->integrate_into(ray, m) : std::uint64_t{0};
      },
      params);
  filter->start_from(start);
  configured_particles_ = filter->particle_count();
  live_ = std::make_unique<LiveLocaliser>(
      std::move(filter), config.live,
      [&io = context.io](std::function<void()> handler) {
        boost::asio::post(io, std::move(handler));
      },
      [this](LocalisedRay&& ray) { deliver(std::move(ray)); });
}

LocaliseStage::~LocaliseStage() {
  stop();
}

void LocaliseStage::start() {
  live_->start();
}

void LocaliseStage::stop() {
  live_->stop();
}

void LocaliseStage::on_ray(const mapping::PlacedRay& ray, const mapping::pose::RovState& state) {
  live_->submit(ray, state);
}

void LocaliseStage::deliver(LocalisedRay&& r) {
  const loc::LocaliserEstimate& e = r.estimate;
  track_->write(e.corrected, e.utc_ns, pose_.estimator().frame(),
                {{"spread_horizontal_m", e.spread_horizontal_m},
                 {"spread_vertical_m", e.spread_vertical_m},
                 {"spread_heading_deg", e.spread_heading_deg},
                 {"particles", e.particles}});
  last_ = e;
  for (const Listener& l : listeners_) l(r.ray, e.corrected);
  road_.on_ray(std::move(r.ray));
}

mapping::pose::RovState LocaliseStage::corrected_now(
    const mapping::pose::RovState& estimated) const {
  return last_ ? loc::corrected_state(estimated, last_->offset) : estimated;
}

std::optional<nlohmann::json> LocaliseStage::status() const {
  const LiveLocaliserStats s = live_->stats();
  const char* state = s.off ? "off" : s.degradations > 0 ? "degraded" : "running";
  nlohmann::json j = {
      {"state", state},
      {"particles", s.particles},
      {"configured_particles", configured_particles_},
      {"rays",
       {{"submitted", s.submitted},
        {"delivered", s.delivered},
        {"waiting", s.waiting},
        {"weighed", s.weighed},
        {"predicted_only", s.predicted_only}}},
      {"resamplings", s.resamplings},
      {"degradations", s.degradations},
      {"max_lag_s", s.max_lag_s},
      {"ms_per_ray",
       s.submitted > 0 ? 1e3 * s.filter_seconds / static_cast<double>(s.submitted) : 0.0}};
  if (last_) {
    j["correction"] = {{"x", last_->offset.shift.x},
                       {"y", last_->offset.shift.y},
                       {"z", last_->offset.shift.z},
                       {"heading_deg", last_->offset.heading_deg}};
    j["spread"] = {{"horizontal_m", last_->spread_horizontal_m},
                   {"vertical_m", last_->spread_vertical_m},
                   {"heading_deg", last_->spread_heading_deg}};
    j["effective_particles"] = last_->effective_particles;
    j["corrected"] = {{"x", last_->corrected.position.x},
                      {"y", last_->corrected.position.y},
                      {"z", last_->corrected.position.z},
                      {"heading_deg", last_->corrected.heading_deg}};
  }
  return j;
}

std::string LocaliseStage::status_line() const {
  const LiveLocaliserStats s = live_->stats();
  if (s.off) return "localise off";
  if (!last_) return fmt::format("localise {} particles", s.particles);
  return fmt::format("localise {} particles, spread {:.2f} m", s.particles,
                     last_->spread_horizontal_m);
}

}  // namespace cavemap::daemon
