#pragma once
// Exports of a map snapshot to the formats other tools read (docs/api.md, "Exports"):
//
// - PLY (binary little-endian): one vertex per occupied cell (p > threshold) at its centre, with
//   its probability as colour (the slice colour map) and as a float property `probability`, and
//   the raw cell value as `value`. MeshLab and CloudCompare read it.
// - XYZ (text): "x y z probability" per occupied cell centre, one line each.
// - OctoMap `.bt` and `.ot`, byte for byte as docs/method.md, "OctoMap's lattice and files"
// describes, so OctoMap's own
//   reader, octovis and octomap-tools load them: depth 16, key = cell key + 32768 (the same
//   lattice, no resampling), unknown cells omitted. `.bt` keeps p > 0.5 as occupied and p < 0.5
//   as free, pruned where eight siblings agree (as OctoMap's writeBinary does); `.ot` keeps each
//   cell's log-odds (as float; inner nodes the maximum of their children) and is not pruned.
//   Cells outside OctoMap's ±32768-cell cube cannot be written and are counted.
//
// PLY and XYZ can also be written in a projected CRS (geo/projected_frame.hpp, UTM): then
// every cell centre is transformed exactly, PLY coordinates are doubles (a float cannot hold
// UTM metres to a centimetre; CloudCompare writes shifted clouds the same way), and the header
// names the CRS and the global shift CloudCompare should apply (docs/georeferencing.md).
//
// Every writer streams to an std::ostream and reports progress in bricks.

#include <cstdint>
#include <functional>
#include <ostream>
#include <string>

#include <tl/expected.hpp>

#include "cavemap/mapping/octree_map.hpp"

namespace cavemap::mapping {

// Called with (done, total) as work proceeds; total is the map's brick count.
using ExportProgress = std::function<void(std::uint64_t done, std::uint64_t total)>;

struct ExportResult {
  std::uint64_t cells = 0;            // cells written (points, or OctoMap leaves before pruning)
  std::uint64_t nodes = 0;            // OctoMap: the tree's node count, as in the header
  std::uint64_t outside_octomap = 0;  // known cells beyond OctoMap's key range, not written
  std::uint64_t bytes = 0;
};

namespace geo {
class ProjectedFrame;
}

struct PointExportOptions {
  double threshold = 0.5;  // a cell is occupied when its probability is above this
  // Non-null: write grid coordinates (easting, northing, height above MSL) of this frame,
  // which must be the map's anchor's. The map needs an anchor.
  const geo::ProjectedFrame* projected = nullptr;
};

[[nodiscard]] tl::expected<ExportResult, std::string> write_ply(
    const MapSnapshot& map, std::ostream& out, PointExportOptions options = {},
    const ExportProgress& progress = {});
[[nodiscard]] tl::expected<ExportResult, std::string> write_xyz(
    const MapSnapshot& map, std::ostream& out, PointExportOptions options = {},
    const ExportProgress& progress = {});

enum class OctomapFormat { binary_bt, full_ot };
[[nodiscard]] tl::expected<ExportResult, std::string> write_octomap(
    const MapSnapshot& map, std::ostream& out, OctomapFormat format,
    const ExportProgress& progress = {});

// OctoMap's key for a cell, if it lies in OctoMap's 16-bit range (docs/method.md, "OctoMap's
// lattice and files").
[[nodiscard]] bool octomap_key_of(CellKey k, std::uint16_t out[3]);

// The slice colour map: probability to RGB (viridis, sampled; unknown is drawn separately).
struct Rgb {
  std::uint8_t r, g, b;
};
[[nodiscard]] Rgb probability_colour(double p);

}  // namespace cavemap::mapping
