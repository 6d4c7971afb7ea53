#include "map_source.hpp"

#include <algorithm>

#include <fmt/format.h>

#include "cavemap/mapping/map_file.hpp"
#include "cavemap/protocol/api/base64.hpp"
#include "progress.hpp"
#include "subcommands.hpp"

namespace cavemap::tools {
namespace {
// The largest page the daemon serves (kMaxChangesBricks in daemon/map_api.hpp).
constexpr int kPageBricks = 4096;
// A page of bricks is a few megabytes: give the daemon's query thread time.
constexpr auto kMapRequestTimeout = std::chrono::seconds(30);
}  // namespace

void add_map_source_options(CLI::App& cmd, MapSourceOptions& o) {
  cmd.add_option("--map", o.file, "read a map file (.cvm) instead of asking the daemon")
      ->check(CLI::ExistingFile);
  add_endpoint_options(cmd, o.endpoint);
}

mapping::MapParams map_params_from_json(const nlohmann::json& p) {
  try {
    if (p.at("brick_side").get<int>() != mapping::MapSnapshot::Geometry::kSide) {
      throw CommandError(fmt::format("the daemon's bricks are {} cells a side, this cavemap's {}",
                                     p.at("brick_side").get<int>(),
                                     mapping::MapSnapshot::Geometry::kSide));
    }
    mapping::MapParams m;
    m.resolution_m = p.at("resolution_m").get<double>();
    m.scale.step = p.at("log_odds_step").get<double>();
    m.scale.clamp_lo = p.at("clamp_low").get<std::uint8_t>();
    m.scale.clamp_hi = p.at("clamp_high").get<std::uint8_t>();
    if (const auto& a = p.at("anchor"); !a.is_null()) {
      m.anchor = mapping::GeoAnchor{a.at("lat_deg").get<double>(), a.at("lon_deg").get<double>(),
                                    a.at("height_m").get<double>()};
    }
    if (!(m.resolution_m > 0) || !(m.scale.step > 0)) throw CommandError("bad map parameters");
    return m;
  } catch (const nlohmann::json::exception& e) {
    throw CommandError(fmt::format("malformed map parameters from the daemon: {}", e.what()));
  }
}

mapping::Slice slice_from_json(const nlohmann::json& j) {
  try {
    mapping::Slice s;
    const auto axis = mapping::parse_slice_axis(j.at("axis").get<std::string>());
    const auto reduce = mapping::parse_slice_reduce(j.at("reduce").get<std::string>());
    if (!axis || !reduce) throw CommandError("malformed SLICE reply: axis or reduce");
    s.axis = *axis;
    s.reduce = *reduce;
    s.position_m = j.at("position").get<double>();
    s.layer = j.at("layer").get<std::int32_t>();
    s.factor = j.at("factor").get<int>();
    s.pixel_m = j.at("pixel_m").get<double>();
    s.origin_u = j.at("origin").at(0).get<double>();
    s.origin_v = j.at("origin").at(1).get<double>();
    s.width = j.at("width").get<int>();
    s.height = j.at("height").get<int>();
    s.map_version = j.at("version").get<std::uint64_t>();
    auto cells = protocol::api::base64_decode(j.at("cells").get<std::string>());
    if (!cells || s.width < 0 || s.height < 0 ||
        cells->size() != static_cast<std::size_t>(s.width) * static_cast<std::size_t>(s.height)) {
      throw CommandError("malformed SLICE reply: cells do not match width × height");
    }
    s.cells = std::move(*cells);
    return s;
  } catch (const nlohmann::json::exception& e) {
    throw CommandError(fmt::format("malformed SLICE reply: {}", e.what()));
  }
}

mapping::MapSnapshot mirror_map(ApiClient& client) {
  client.set_timeout(kMapRequestTimeout);
  const nlohmann::json info = client.request({{"cmd", "map_info"}}, "MAP_INFO");
  const std::uint64_t total = info.value("bricks", std::uint64_t{0});
  Progress progress("reading the map");
  while (true) {
    std::optional<mapping::OctreeMap> map;
    std::uint64_t version = 0;
    std::string lineage;
    nlohmann::json after = nullptr;
    std::uint64_t received = 0;
    bool restart = false;
    while (true) {
      nlohmann::json req = {{"cmd", "changes"}, {"since", 0}, {"max_bricks", kPageBricks}};
      if (!after.is_null()) req["after"] = after;
      const nlohmann::json page = client.request(req, "CHANGES");
      if (!map) {
        // The first page's version is the mirror's: later pages may hold newer bricks, which
        // is harmless, and anything changed after it is in the next "changes since" anyway.
        map.emplace(map_params_from_json(page.at("params")));
        version = page.at("version").get<std::uint64_t>();
        lineage = page.at("lineage").get<std::string>();
      } else if (page.at("lineage").get<std::string>() != lineage) {
        restart = true;  // the daemon started a new map while we read: start again
        break;
      }
      for (const auto& b : page.at("bricks")) {
        const auto& k = b.at("key");
        const mapping::BrickKey key{k.at(0).get<std::int32_t>(), k.at(1).get<std::int32_t>(),
                                    k.at(2).get<std::int32_t>()};
        const auto cells = protocol::api::base64_decode(b.at("cells").get<std::string>());
        if (!cells || cells->size() != mapping::OctreeMap::kBrickCells) {
          throw CommandError("malformed CHANGES reply: a brick's cells have the wrong size");
        }
        std::copy(cells->begin(), cells->end(), map->brick_for_write(key));
        ++received;
      }
      progress.update(received, std::max(total, received));
      if (page.at("complete").get<bool>()) break;
      after = page.at("next");
      if (after.is_null())
        throw CommandError("malformed CHANGES reply: incomplete without \"next\"");
    }
    if (restart) continue;
    progress.finish();
    map->set_version(version);
    return map->snapshot();
  }
}

mapping::MapSnapshot load_map_source(const MapSourceOptions& o) {
  if (!o.file.empty()) {
    auto map = mapping::load_map<mapping::kDefaultBrickLog2>(o.file);
    if (!map) throw CommandError(map.error());
    return map->snapshot();
  }
  ApiClient client(o.endpoint);
  return mirror_map(client);
}

}  // namespace cavemap::tools
