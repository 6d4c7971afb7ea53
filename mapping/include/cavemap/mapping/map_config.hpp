#pragma once
// The `map` section of cavemapd.json (docs/config.md): the map, its beam model, the fixed pose
// (used when pose.enabled is false, and for raw captures), and the map worker's settings. Parsed
// here rather than in the daemon so that `cavemap map` builds maps with exactly the daemon's
// settings.

#include <chrono>
#include <cstddef>
#include <optional>
#include <string>

#include "cavemap/mapping/beam_model.hpp"
#include "cavemap/mapping/map_params.hpp"
#include "cavemap/mapping/ray_source.hpp"
#include "cavemap/mapping/wall_fill.hpp"
#include "cavemap/protocol/common/config_keys.hpp"
#include "cavemap/protocol/common/config_reader.hpp"

namespace cavemap::mapping {

struct MapConfig {
  bool enabled = true;
  double resolution_m = 0.1;
  // Cell clamps as probabilities (OctoMap's defaults): a cell can always change its mind.
  double clamp_min = 0.1192;
  double clamp_max = 0.971;
  std::optional<GeoAnchor> anchor;  // until the pose estimator supplies one
  BeamModelParams beam;
  FixedPose fixed_pose;

  // cavemapd's map worker.
  std::string file = "map.cvm";  // in the state directory
  std::chrono::seconds save_interval{60};
  // A snapshot is published as soon as rays are integrated, at most once this often.
  std::chrono::milliseconds publish_interval{10};
  std::size_t queue_rays = 4096;  // rays waiting for the writer; more are dropped

  // Wall filling (map.fill, docs/fill.md): the API's `fill` request runs with these.
  FillParams fill;
  std::size_t fill_keep_files = 5;  // fill-*.cvm files kept in the state directory

  // The map's own parameters.
  [[nodiscard]] MapParams map_params() const;
  friend bool operator==(const MapConfig&, const MapConfig&) = default;
};

// Reads the section from `node` and checks it (node.finish() included). Throws
// protocol::ConfigError naming the key, e.g. "map.beam.min_range_m: -1 is out of range (0..100)".
[[nodiscard]] MapConfig parse_map_config(protocol::ConfigNode& node);
// The section's keys and defaults ("beam.fan.free_p"), for the docs and sample check.
[[nodiscard]] protocol::KeyDefaults map_defaults();

}  // namespace cavemap::mapping
