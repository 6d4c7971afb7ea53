#pragma once
// The ROV's track into the acquisition log: the state each ray was placed with, on /pose
// (docs/acquisition-log.md), at most five a second of ping time, so that `cavemap track` can
// draw where the ROV went from a log alone.

namespace cavemap::daemon {

class AcquisitionLog;
class PoseComponent;

void log_pose_track(PoseComponent& pose, AcquisitionLog& log);

}  // namespace cavemap::daemon
