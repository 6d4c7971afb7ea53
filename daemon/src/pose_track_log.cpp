#include "pose_track_log.hpp"

#include <cstdint>

#include <nlohmann/json.hpp>

#include "cavemap/daemon/acquisition_log.hpp"
#include "cavemap/daemon/pose_component.hpp"
#include "cavemap/protocol/acqlog/channel_layout.hpp"

namespace cavemap::daemon {
namespace {

// Five a second: a track sharper than the ROV moves, at a few hundred bytes a second.
constexpr std::int64_t kMinIntervalNs = 200'000'000;

}  // namespace

void log_pose_track(PoseComponent& pose, AcquisitionLog& log) {
  pose.add_ray_sink([&pose, &log, last_ns = std::int64_t{0},
                     first = true](const mapping::PlacedRay& ray) mutable {
    const auto& state = pose.pipeline().last_placed_state();
    if (!state) return;
    if (!first && state->t_ns - last_ns < kMinIntervalNs) return;
    first = false;
    last_ns = state->t_ns;
    nlohmann::json j = {{"x", state->position.x},
                        {"y", state->position.y},
                        {"z", state->position.z},
                        {"heading_deg", state->heading_deg},
                        {"sigma_horizontal_m", state->sigma_horizontal_m},
                        {"sigma_vertical_m", state->sigma_vertical_m}};
    if (const auto& frame = pose.pipeline().estimator().frame()) {
      const auto g = frame->to_geodetic(state->position);
      j["lat_deg"] = g.lat_deg;
      j["lon_deg"] = g.lon_deg;
    }
    const std::string text = j.dump();
    log.log_derived(protocol::acqlog::kPoseTopic, protocol::acqlog::kPoseFormat,
                    {state->t_ns, ray.time_ns}, protocol::ByteVector(text.begin(), text.end()));
  });
}

}  // namespace cavemap::daemon
