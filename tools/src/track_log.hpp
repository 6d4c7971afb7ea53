#pragma once
// The ROV's track from acquisition logs (docs/georeferencing.md, "The track"): the positions
// on one topic, with the local frame's anchor the log recorded on /map/anchor.
//
// The topic's channel says what its messages are by its "format" metadata:
// cavemap.pose.json (/pose, the pose estimator's state; a corrected pose on another topic in
// the same format reads the same way) or cavemap.placed_ray.1 (/map/rays: the transducer's
// position at each ping, for logs older than /pose).

#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include <tl/expected.hpp>

#include "cavemap/mapping/map_params.hpp"
#include "cavemap/mapping/vec3.hpp"

namespace cavemap::tools {

struct TrackPoint {
  std::int64_t utc_ns = 0;
  mapping::Vec3 local;  // x east, y north, z up (m)
};

struct Track {
  std::string topic;
  std::string format;
  std::vector<TrackPoint> points;  // in time order
  std::optional<mapping::GeoAnchor> anchor;
  std::uint64_t bad_messages = 0;  // messages on the topic that did not decode
};

// Reads every log in order. An error names a log that is not one, or a topic no log carries
// (with the topics that could be a track).
[[nodiscard]] tl::expected<Track, std::string> read_track(
    const std::vector<std::filesystem::path>& logs, const std::string& topic);

}  // namespace cavemap::tools
