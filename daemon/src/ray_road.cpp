#include "cavemap/daemon/ray_road.hpp"

#include <string>

#include <nlohmann/json.hpp>

#include "cavemap/daemon/acquisition_log.hpp"
#include "cavemap/daemon/config.hpp"
#include "cavemap/daemon/map_worker.hpp"
#include "cavemap/drivers/bus.hpp"
#include "cavemap/drivers/clock.hpp"
#include "cavemap/mapping/placed_ray_codec.hpp"
#include "cavemap/protocol/acqlog/channel_layout.hpp"
#include "cavemap/protocol/common/log.hpp"

namespace cavemap::daemon {

RayRoad::RayRoad(AppContext& context, MapWorker* map, AcquisitionLog& log,
                 std::unique_ptr<mapping::RaySource> fixed_source)
    : context_(context),
      map_(map),
      log_(log),
      fixed_source_(std::move(fixed_source)),
      logger_(log::get("map")) {
  const mapping::BeamModelParams& beam = context.config.map.beam;
  if (beam.shape == mapping::BeamShape::fan) {
    reader_.emplace(beam.fan.detection, mapping::wall_slope_params(beam.fan));
  }
}

RayRoad::~RayRoad() {
  stop();
}

void RayRoad::start() {
  if (!fixed_source_ || subscription_) return;
  subscription_ =
      context_.bus.subscribe([this](std::string_view device, const protocol::Record& record) {
        fixed_source_->on_record(device, record,
                                 [this](mapping::PlacedRay&& ray) { on_ray(std::move(ray)); });
        const std::uint64_t rejected = fixed_source_->rejected();
        if (rejected == rejected_) return;
        if (rejected_ == 0) {
          logger_->warn("a sonar ping could not be placed (no bins or no bin length); counting");
        }
        rejected_ = rejected;
        if (map_ != nullptr) map_->set_rejected(rejected_);
      });
}

void RayRoad::stop() {
  if (!subscription_) return;
  context_.bus.unsubscribe(*subscription_);
  subscription_.reset();
  fixed_source_->flush([this](mapping::PlacedRay&& ray) { on_ray(std::move(ray)); });
}

void RayRoad::on_ray(mapping::PlacedRay ray) {
  if (reader_ && !ray.reading) ray.reading = reader_->read(ray);
  ++rays_;
  if (ray.reading) {
    if (ray.reading->learning) ++learning_;
    if (ray.reading->blocked_in_near_field) ++blocked_;
    if (ray.reading->first) ++with_return_;
  }
  // The log's times: the ping's UTC receive time, and the monotonic time it was placed.
  log_.log_derived(protocol::acqlog::kPlacedRaysTopic, protocol::acqlog::kPlacedRayFormat,
                   {drivers::now().steady_ns, ray.time_ns}, mapping::encode_placed_ray(ray));
  for (const Listener& l : listeners_) l(ray);
  if (map_ != nullptr) map_->submit(std::move(ray));
}

void RayRoad::on_anchor(const mapping::GeoAnchor& a) {
  const nlohmann::json j = {
      {"lat_deg", a.lat_deg}, {"lon_deg", a.lon_deg}, {"height_m", a.height_m}};
  const std::string text = j.dump();
  log_.log_derived(protocol::acqlog::kAnchorTopic, protocol::acqlog::kAnchorFormat, drivers::now(),
                   protocol::ByteVector(text.begin(), text.end()));
  if (map_ != nullptr) map_->set_anchor(a);
}

std::optional<nlohmann::json> RayRoad::status() const {
  nlohmann::json j = {{"placement", fixed_source_ ? "fixed_pose" : "pose"},
                      {"rays", rays_},
                      {"rejected", rejected_}};
  if (reader_) {
    const mapping::EchoDetector& detector = reader_->detector();
    j["reading"] = {
        {"with_return", with_return_},
        {"learning", learning_},
        {"blocked_in_near_field", blocked_},
        {"near_field_m", detector.near_field_bins() * (rays_ > 0 ? detector.bin_length_m() : 0.0)}};
  }
  return j;
}

}  // namespace cavemap::daemon
