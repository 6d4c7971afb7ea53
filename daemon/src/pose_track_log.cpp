#include "pose_track_log.hpp"

#include <string>

#include "cavemap/daemon/acquisition_log.hpp"
#include "cavemap/daemon/pose_component.hpp"
#include "cavemap/protocol/acqlog/channel_layout.hpp"

namespace cavemap::daemon {
namespace {

// Five a second: a track sharper than the ROV moves, at a few hundred bytes a second.
constexpr std::int64_t kMinIntervalNs = 200'000'000;

}  // namespace

void PoseTrackWriter::write(const mapping::pose::RovState& state, std::int64_t utc_ns,
                            const std::optional<mapping::pose::LocalFrame>& frame,
                            const nlohmann::json& extra) {
  if (!first_ && state.t_ns - last_ns_ < kMinIntervalNs) return;
  first_ = false;
  last_ns_ = state.t_ns;
  nlohmann::json j = {{"x", state.position.x},
                      {"y", state.position.y},
                      {"z", state.position.z},
                      {"heading_deg", state.heading_deg},
                      {"sigma_horizontal_m", state.sigma_horizontal_m},
                      {"sigma_vertical_m", state.sigma_vertical_m}};
  if (frame) {
    const auto g = frame->to_geodetic(state.position);
    j["lat_deg"] = g.lat_deg;
    j["lon_deg"] = g.lon_deg;
  }
  j.update(extra);
  const std::string text = j.dump();
  log_.log_derived(topic_, protocol::acqlog::kPoseFormat, {state.t_ns, utc_ns},
                   protocol::ByteVector(text.begin(), text.end()));
}

void log_pose_track(PoseComponent& pose, AcquisitionLog& log) {
  pose.add_ray_sink([&pose, writer = PoseTrackWriter(log, protocol::acqlog::kPoseTopic)](
                        const mapping::PlacedRay& ray) mutable {
    const auto& state = pose.pipeline().last_placed_state();
    if (!state) return;
    writer.write(*state, ray.time_ns, pose.pipeline().estimator().frame());
  });
}

}  // namespace cavemap::daemon
