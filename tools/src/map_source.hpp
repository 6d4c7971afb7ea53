#pragma once
// Where `cavemap slice` and `cavemap export` get a map: a map file (`--map FILE`), or a live
// daemon, mirrored brick by brick through the API's `changes` request (docs/api.md).

#include <filesystem>
#include <memory>
#include <optional>
#include <string>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include "api_client.hpp"
#include "cavemap/mapping/map_slice.hpp"
#include "cavemap/mapping/octree_map.hpp"

namespace cavemap::tools {

struct MapSourceOptions {
  std::filesystem::path file;  // empty: the daemon
  ApiEndpoint endpoint;
};
// --map, --host, --port, --token.
void add_map_source_options(CLI::App& cmd, MapSourceOptions& options);

// The whole map as a snapshot. Throws CommandError (bad file, no daemon, no map yet).
[[nodiscard]] mapping::MapSnapshot load_map_source(const MapSourceOptions& options);
// A live daemon's map, mirrored through `changes` (pages of bricks), with a progress bar.
[[nodiscard]] mapping::MapSnapshot mirror_map(ApiClient& client);

// What the API's params object describes (throws CommandError for anything unusable).
[[nodiscard]] mapping::MapParams map_params_from_json(const nlohmann::json& params);
// A SLICE reply back into a Slice (throws CommandError on a malformed reply).
[[nodiscard]] mapping::Slice slice_from_json(const nlohmann::json& reply);

}  // namespace cavemap::tools
