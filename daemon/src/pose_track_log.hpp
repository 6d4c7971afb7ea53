#pragma once
// The ROV's track into the acquisition log: the state each ray was placed with, on /pose
// (docs/acquisition-log.md), at most five a second of ping time, so that `cavemap track` can
// draw where the ROV went from a log alone. The live localiser's corrected track goes on
// /pose/corrected in the same shape, through the same throttle.

#include <cstdint>
#include <optional>
#include <string_view>

#include <nlohmann/json.hpp>

#include "cavemap/mapping/pose/local_frame.hpp"
#include "cavemap/mapping/pose/rov_state.hpp"

namespace cavemap::daemon {

class AcquisitionLog;
class PoseComponent;

void log_pose_track(PoseComponent& pose, AcquisitionLog& log);

// One state on a track topic, at most five a second of ping time.
class PoseTrackWriter {
 public:
  PoseTrackWriter(AcquisitionLog& log, std::string_view topic) : log_(log), topic_(topic) {}
  // `extra` members are added to the state's (the corrected track's spread).
  void write(const mapping::pose::RovState& state, std::int64_t utc_ns,
             const std::optional<mapping::pose::LocalFrame>& frame,
             const nlohmann::json& extra = nlohmann::json::object());

 private:
  AcquisitionLog& log_;
  std::string_view topic_;
  std::int64_t last_ns_ = 0;
  bool first_ = true;
};

}  // namespace cavemap::daemon
