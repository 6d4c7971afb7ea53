#pragma once
// Foxglove's well-known message schemas, in their JSON encoding, for what cavemap shows: the
// map as foxglove.PointCloud, a slice as foxglove.Grid, the ROV, its track and the sonar beam
// as foxglove.SceneUpdate, positions as foxglove.LocationFix (docs/viewer.md). Lichtblick and
// Foxglove draw these by their schema name, live (the Foxglove WebSocket server) and from a
// recorded dive (the acquisition log's derived channels). Field names are the schemas' own;
// bytes fields are base64, as the JSON encoding requires.

#include <array>
#include <atomic>
#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include <nlohmann/json.hpp>

#include "cavemap/mapping/map_slice.hpp"
#include "cavemap/mapping/octree_map.hpp"
#include "cavemap/viewer/live_model.hpp"

namespace cavemap::viewer::foxglove {

inline constexpr std::string_view kPointCloud = "foxglove.PointCloud";
inline constexpr std::string_view kGrid = "foxglove.Grid";
inline constexpr std::string_view kSceneUpdate = "foxglove.SceneUpdate";
inline constexpr std::string_view kLocationFix = "foxglove.LocationFix";
// Every message is in this frame: the map's local frame (x east, y north, z up, metres).
inline constexpr std::string_view kFrame = "map";

// A channel both the WebSocket server advertises and the acquisition log writes.
struct Topic {
  std::string_view topic;
  std::string_view schema_name;
  std::string_view description;
};
inline constexpr Topic kMapPoints{"/map/points", kPointCloud, "occupied cells of the map"};
inline constexpr Topic kMapSlice{"/map/slice", kGrid, "horizontal slice at the ROV's depth"};
inline constexpr Topic kPoseScene{"/pose/scene", kSceneUpdate, "the ROV and the sonar beam"};
inline constexpr Topic kPoseTrack{"/pose/track", kSceneUpdate, "the ROV's track"};
inline constexpr Topic kPoseLocation{"/pose/location", kLocationFix, "the ROV's position"};
inline constexpr Topic kGpsLocation{"/gps/location", kLocationFix, "the boat's GPS fix"};
[[nodiscard]] std::span<const Topic> topics();

// The JSON Schema (jsonschema encoding) of one of the four schema names; empty if unknown.
[[nodiscard]] const std::string& schema(std::string_view name);

[[nodiscard]] nlohmann::json timestamp(std::int64_t utc_ns);

struct CloudOptions {
  std::size_t max_points = 1'000'000;
  std::uint8_t min_value = mapping::kUnknownCell + 1;  // p > 0.5
  // Raised (by a stopping work thread), the build gives up and returns no message.
  const std::atomic<bool>* cancel = nullptr;
};
struct Cloud {
  std::string json;  // the foxglove.PointCloud message; empty when cancelled
  std::size_t points = 0;
  int factor = 1;  // 1: one point per occupied cell; k: one per k × k × k block, its strongest
};
// The occupied cells' centres with an `occupancy` field (the probability). Over max_points,
// the cloud is coarsened (factor 2, 4, ...) until it fits, so a huge map still arrives whole.
[[nodiscard]] Cloud point_cloud(const mapping::MapSnapshot& snap, std::int64_t utc_ns,
                                const CloudOptions& options = {});

// A z slice as a grid of `occupancy` (float32 probability, NaN where unknown).
[[nodiscard]] std::string grid(const mapping::Slice& slice, const mapping::MapParams& params,
                               std::int64_t utc_ns);

// Blocks a side a plan grid is coarsened to at most, so a wide map stays a small message.
inline constexpr int kMaxGridSide = 1024;
// The plan slice of the map's known box `known` at the ROV's depth (the box's middle without
// one), coarsened to at most kMaxGridSide a side: what a viewer of the live map or of a
// recorded dive shows beside the cloud. Empty when the plane holds more than max_cells cells
// or `cancel` is raised.
[[nodiscard]] std::string depth_grid(const mapping::MapSnapshot& snap, const mapping::KeyBox& known,
                                     std::optional<double> depth_m, std::int64_t utc_ns,
                                     std::uint64_t max_cells, const std::atomic<bool>* cancel);

// The ROV body, its heading arrow and the fan of the recent beams.
[[nodiscard]] nlohmann::json pose_scene(const PoseSample* pose,
                                        std::span<const BeamSample* const> beams,
                                        double beam_width_deg, std::int64_t utc_ns);
[[nodiscard]] nlohmann::json track_scene(std::span<const mapping::Vec3> track, std::int64_t utc_ns);
// sigma_h_m / sigma_v_m: 1-sigma; negative = unknown covariance.
[[nodiscard]] nlohmann::json location_fix(double lat_deg, double lon_deg, double alt_m,
                                          double sigma_h_m, double sigma_v_m, bool approximated,
                                          std::int64_t utc_ns);

// Orientation (x, y, z, w) of a body with x forward, y left, z up, in the local frame (east,
// north, up), from a true heading (clockwise from north), pitch (nose up) and roll (starboard
// down), all in degrees.
[[nodiscard]] std::array<double, 4> orientation(double heading_deg, double pitch_deg,
                                                double roll_deg);

}  // namespace cavemap::viewer::foxglove
