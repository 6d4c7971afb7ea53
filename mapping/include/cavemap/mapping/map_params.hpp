#pragma once
// What a map is, apart from its cells: the lattice, the cell scale, and where it is on Earth.

#include <cstdint>
#include <optional>

#include "cavemap/mapping/log_odds.hpp"

namespace cavemap::mapping {

// The geodetic position (WGS84) of the local frame's origin; the frame is east-north-up there
// (GeographicLib LocalCartesian, docs/pose.md). Exports use it to geo-reference the map.
struct GeoAnchor {
  double lat_deg = 0.0;
  double lon_deg = 0.0;
  double height_m = 0.0;  // ellipsoidal height
  friend bool operator==(const GeoAnchor&, const GeoAnchor&) = default;
};

struct MapParams {
  double resolution_m = 0.1;  // cell edge
  LogOddsScale scale;
  std::optional<GeoAnchor> anchor;
  friend bool operator==(const MapParams&, const MapParams&) = default;
};

// Per-map figures for status and benchmarks.
struct MapStats {
  std::uint64_t bricks = 0;       // allocated bricks (or, for the array, its bytes / brick)
  std::uint64_t inner_nodes = 0;  // octree nodes above the bricks
  std::uint64_t bytes = 0;        // memory reachable from this map (shared parts counted fully)
  std::uint64_t known_cells = 0;  // cells != unknown; only when asked for (a scan of every brick)
  std::uint64_t version = 0;
  int root_level = 0;
};

}  // namespace cavemap::mapping
