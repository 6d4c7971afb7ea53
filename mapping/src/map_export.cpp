#include "cavemap/mapping/map_export.hpp"

#include <algorithm>
#include <array>
#include <bit>
#include <cmath>
#include <cstring>
#include <limits>
#include <sstream>
#include <vector>

#include <fmt/format.h>

#include "cavemap/mapping/geo/projected_frame.hpp"

namespace cavemap::mapping {
namespace {

using SnapshotGeometry = MapSnapshot::Geometry;
using SnapshotBrick = BrickView<MapSnapshot::kBrickLog2>;

// OctoMap's tree depth and key offset (docs/method.md, "OctoMap's lattice and files": key =
// floor(coord/res) + 32768).
constexpr int kOctomapDepth = 16;
constexpr std::int64_t kOctomapKeyOffset = 32768;

template <class F>
void for_each_known_cell(const MapSnapshot& map, const ExportProgress& progress, F&& f) {
  const std::uint64_t total = map.stats().bricks;
  std::uint64_t done = 0;
  map.for_each_brick([&](const SnapshotBrick& b) {
    for (int i = 0; i < SnapshotGeometry::kCells; ++i) {
      if (b.cells[i] != kUnknownCell) f(SnapshotGeometry::cell_at(b.key, i), b.cells[i]);
    }
    ++done;
    // Every 256 bricks: often enough for a bar, rarely enough to cost nothing.
    if (progress && (done % 256 == 0 || done == total)) progress(done, total);
  });
}

void put_f32(std::string& out, float v) {
  static_assert(std::endian::native == std::endian::little, "files are little-endian");
  char b[4];
  std::memcpy(b, &v, 4);
  out.append(b, 4);
}

bool occupied(const MapSnapshot& map, std::uint8_t v, double threshold) {
  return map.scale().probability(v) > threshold;
}

void put_f64(std::string& out, double v) {
  char b[8];
  std::memcpy(b, &v, 8);
  out.append(b, 8);
}

// A projected export needs the map's own anchor: the frame's must be it.
std::optional<std::string> check_projection(const MapSnapshot& map,
                                            const PointExportOptions& options) {
  if (options.projected == nullptr) return std::nullopt;
  const auto& a = map.params().anchor;
  if (!a) return std::string("the map has no geodetic anchor: it cannot be georeferenced");
  const auto& f = options.projected->local_frame().anchor();
  if (f.lat_deg != a->lat_deg || f.lon_deg != a->lon_deg || f.height_m != a->height_m) {
    return std::string("the projection is not at the map's anchor");
  }
  return std::nullopt;
}

std::string cell_outside(const geo::ProjectedFrame& frame, Vec3 c) {
  return fmt::format(
      "the cell at ({:.2f}, {:.2f}, {:.2f}) m cannot be projected in {}: choose "
      "another zone (--epsg)",
      c.x, c.y, c.z, frame.name());
}

std::string projection_comments(const geo::ProjectedFrame& f) {
  const Vec3 s = f.global_shift();
  return fmt::format(
      "comment crs EPSG:{} {}: x easting, y northing (m), z height above mean sea level (m)\n"
      "comment global_shift {:.0f} {:.0f} {:.0f} (CloudCompare's Global Shift: local = global + "
      "shift)\n",
      f.epsg(), f.name(), s.x, s.y, s.z);
}

// A known cell in OctoMap's key space: its Morton code (three bits per level, z y x, root
// level first) orders cells exactly as OctoMap's depth-first writers visit them.
struct OctoCell {
  std::uint64_t morton;
  std::uint8_t value;
};

std::uint64_t morton_of(const std::uint16_t k[3]) {
  std::uint64_t m = 0;
  for (int bit = kOctomapDepth - 1; bit >= 0; --bit) {
    const auto group = static_cast<std::uint64_t>(((k[0] >> bit) & 1) | (((k[1] >> bit) & 1) << 1) |
                                                  (((k[2] >> bit) & 1) << 2));
    m = (m << 3) | group;
  }
  return m;
}

// The child index (0..7) of a cell's ancestor at `depth` (root = 0): OctoMap's
// pos = bx | by << 1 | bz << 2 from bit 15 − depth of the keys.
int child_at(std::uint64_t morton, int depth) {
  return static_cast<int>((morton >> (3 * (kOctomapDepth - 1 - depth))) & 7);
}

class OctomapWriter {
 public:
  OctomapWriter(const MapSnapshot& map, const std::vector<OctoCell>& cells)
      : map_(map), cells_(cells) {}

  // .bt (writeBinaryNode): 2 bytes per inner node, 2-bit child codes, pre-order. Returns the
  // node's code as its parent sees it: 1 free leaf, 2 occupied leaf, 3 inner (bytes written).
  int bt(std::size_t lo, std::size_t hi, int depth, std::string& out) {
    if (depth == kOctomapDepth) {
      ++nodes_;
      return cells_[lo].value > kUnknownCell ? 2 : 1;
    }
    const std::size_t pos = out.size();
    const std::uint64_t before = nodes_;
    out.append(2, '\0');
    std::array<int, 8> codes{};
    for (std::size_t i = lo; i < hi;) {
      const int c = child_at(cells_[i].morton, depth);
      std::size_t j = i;
      while (j < hi && child_at(cells_[j].morton, depth) == c) ++j;
      codes[static_cast<std::size_t>(c)] = bt(i, j, depth + 1, out);
      i = j;
    }
    // OctoMap's prune(): eight leaf children that agree become one leaf (never the root).
    if (depth > 0 && (codes[0] == 1 || codes[0] == 2) &&
        std::all_of(codes.begin(), codes.end(), [&](int c) { return c == codes[0]; })) {
      out.resize(pos);
      nodes_ = before + 1;
      return codes[0];
    }
    for (std::size_t c = 0; c < 8; ++c) {
      out[pos + c / 4] = static_cast<char>(static_cast<unsigned char>(out[pos + c / 4]) |
                                           (codes[c] << (2 * (c % 4))));
    }
    ++nodes_;
    return 3;
  }

  // .ot (writeNodesRecurs): per node a float log-odds and a child bitmask, pre-order; an inner
  // node holds the maximum of its children (what updateInnerOccupancy computes).
  float ot(std::size_t lo, std::size_t hi, int depth, std::string& out) {
    ++nodes_;
    if (depth == kOctomapDepth) {
      const auto v = static_cast<float>(map_.scale().log_odds(cells_[lo].value));
      put_f32(out, v);
      out.push_back('\0');
      return v;
    }
    const std::size_t pos = out.size();
    out.append(5, '\0');
    float best = -std::numeric_limits<float>::infinity();
    unsigned mask = 0;
    for (std::size_t i = lo; i < hi;) {
      const int c = child_at(cells_[i].morton, depth);
      std::size_t j = i;
      while (j < hi && child_at(cells_[j].morton, depth) == c) ++j;
      mask |= 1U << c;
      best = std::max(best, ot(i, j, depth + 1, out));
      i = j;
    }
    std::memcpy(out.data() + pos, &best, 4);
    out[pos + 4] = static_cast<char>(mask);
    return best;
  }

  [[nodiscard]] std::uint64_t nodes() const { return nodes_; }

 private:
  const MapSnapshot& map_;
  const std::vector<OctoCell>& cells_;
  std::uint64_t nodes_ = 0;
};

tl::expected<ExportResult, std::string> finish(std::ostream& out, ExportResult r) {
  out.flush();
  if (!out) return tl::unexpected(std::string("write failed"));
  return r;
}

}  // namespace

bool octomap_key_of(CellKey k, std::uint16_t out[3]) {
  const std::int64_t v[3] = {std::int64_t{k.x} + kOctomapKeyOffset,
                             std::int64_t{k.y} + kOctomapKeyOffset,
                             std::int64_t{k.z} + kOctomapKeyOffset};
  for (int i = 0; i < 3; ++i) {
    if (v[i] < 0 || v[i] > 0xFFFF) return false;
    out[i] = static_cast<std::uint16_t>(v[i]);
  }
  return true;
}

Rgb probability_colour(double p) {
  // matplotlib's viridis at 0, 1/8, ..., 1: perceptually uniform and readable when printed in
  // grey, so free water (dark) and walls (bright) stay apart for colour-blind readers too.
  static constexpr std::array<Rgb, 9> kStops = {{{68, 1, 84},
                                                 {71, 44, 122},
                                                 {59, 81, 139},
                                                 {44, 113, 142},
                                                 {33, 144, 141},
                                                 {39, 173, 129},
                                                 {92, 200, 99},
                                                 {170, 220, 50},
                                                 {253, 231, 37}}};
  const double t = std::clamp(std::isfinite(p) ? p : 0.0, 0.0, 1.0) * 8.0;
  const auto i = std::min<std::size_t>(static_cast<std::size_t>(t), 7);
  const double f = t - static_cast<double>(i);
  const auto mix = [f](std::uint8_t a, std::uint8_t b) {
    return static_cast<std::uint8_t>(std::lround(a + (b - a) * f));
  };
  return {mix(kStops[i].r, kStops[i + 1].r), mix(kStops[i].g, kStops[i + 1].g),
          mix(kStops[i].b, kStops[i + 1].b)};
}

tl::expected<ExportResult, std::string> write_ply(const MapSnapshot& map, std::ostream& out,
                                                  PointExportOptions options,
                                                  const ExportProgress& progress) {
  if (auto bad = check_projection(map, options)) return tl::unexpected(*bad);
  const geo::ProjectedFrame* proj = options.projected;
  // Two passes (count, then write) so the file streams: nothing the size of the map is held.
  std::uint64_t n = 0;
  for_each_known_cell(map, {},
                      [&](CellKey, std::uint8_t v) { n += occupied(map, v, options.threshold); });
  std::string header = "ply\nformat binary_little_endian 1.0\n";
  header += fmt::format("comment cavemap map version {}, {} m cells, occupied: p > {}\n",
                        map.version(), map.resolution(), options.threshold);
  if (const auto& a = map.params().anchor) {
    header += fmt::format(
        "comment origin lat {:.9f} lon {:.9f} height {:.3f} m (WGS84), x east y north z up\n",
        a->lat_deg, a->lon_deg, a->height_m);
  }
  if (proj != nullptr) header += projection_comments(*proj);
  header += fmt::format("element vertex {}\n", n);
  header += proj != nullptr ? "property double x\nproperty double y\nproperty double z\n"
                            : "property float x\nproperty float y\nproperty float z\n";
  header +=
      "property uchar red\nproperty uchar green\nproperty uchar blue\n"
      "property float probability\nproperty uchar value\nend_header\n";
  out << header;
  ExportResult r;
  r.bytes = header.size();
  std::string chunk;
  std::optional<std::string> failed;
  for_each_known_cell(map, progress, [&](CellKey k, std::uint8_t v) {
    if (failed || !occupied(map, v, options.threshold)) return;
    const Vec3 c = center_of(k, map.resolution());
    const double p = map.scale().probability(v);
    const Rgb rgb = probability_colour(p);
    if (proj != nullptr) {
      const auto g = proj->to_projected(c);
      if (!g) {
        failed = cell_outside(*proj, c);
        return;
      }
      put_f64(chunk, g->x);
      put_f64(chunk, g->y);
      put_f64(chunk, g->z);
    } else {
      put_f32(chunk, static_cast<float>(c.x));
      put_f32(chunk, static_cast<float>(c.y));
      put_f32(chunk, static_cast<float>(c.z));
    }
    chunk.push_back(static_cast<char>(rgb.r));
    chunk.push_back(static_cast<char>(rgb.g));
    chunk.push_back(static_cast<char>(rgb.b));
    put_f32(chunk, static_cast<float>(p));
    chunk.push_back(static_cast<char>(v));
    ++r.cells;
    if (chunk.size() >= 1 << 16) {
      out.write(chunk.data(), static_cast<std::streamsize>(chunk.size()));
      r.bytes += chunk.size();
      chunk.clear();
    }
  });
  if (failed) return tl::unexpected(*failed);
  out.write(chunk.data(), static_cast<std::streamsize>(chunk.size()));
  r.bytes += chunk.size();
  return finish(out, r);
}

tl::expected<ExportResult, std::string> write_xyz(const MapSnapshot& map, std::ostream& out,
                                                  PointExportOptions options,
                                                  const ExportProgress& progress) {
  if (auto bad = check_projection(map, options)) return tl::unexpected(*bad);
  const geo::ProjectedFrame* proj = options.projected;
  ExportResult r;
  std::string chunk;
  std::optional<std::string> failed;
  for_each_known_cell(map, progress, [&](CellKey k, std::uint8_t v) {
    if (failed || !occupied(map, v, options.threshold)) return;
    Vec3 c = center_of(k, map.resolution());
    if (proj != nullptr) {
      const auto g = proj->to_projected(c);
      if (!g) {
        failed = cell_outside(*proj, c);
        return;
      }
      c = *g;
    }
    // Millimetres are far below any cell size; four decimals keep p distinguishable per value.
    fmt::format_to(std::back_inserter(chunk), "{:.3f} {:.3f} {:.3f} {:.4f}\n", c.x, c.y, c.z,
                   map.scale().probability(v));
    ++r.cells;
    if (chunk.size() >= 1 << 16) {
      out << chunk;
      r.bytes += chunk.size();
      chunk.clear();
    }
  });
  if (failed) return tl::unexpected(*failed);
  out << chunk;
  r.bytes += chunk.size();
  return finish(out, r);
}

tl::expected<ExportResult, std::string> write_octomap(const MapSnapshot& map, std::ostream& out,
                                                      OctomapFormat format,
                                                      const ExportProgress& progress) {
  ExportResult r;
  std::vector<OctoCell> cells;
  for_each_known_cell(map, progress, [&](CellKey k, std::uint8_t v) {
    std::uint16_t key[3];
    if (!octomap_key_of(k, key)) {
      ++r.outside_octomap;
      return;
    }
    cells.push_back({morton_of(key), v});
  });
  std::sort(cells.begin(), cells.end(),
            [](const OctoCell& a, const OctoCell& b) { return a.morton < b.morton; });
  r.cells = cells.size();
  OctomapWriter writer(map, cells);
  std::string data;
  if (!cells.empty()) {
    if (format == OctomapFormat::binary_bt) {
      (void)writer.bt(0, cells.size(), 0, data);
    } else {
      (void)writer.ot(0, cells.size(), 0, data);
    }
  }
  r.nodes = writer.nodes();
  // The header exactly as AbstractOcTree writes it; `res` with the default ostream precision.
  std::ostringstream header;
  header << (format == OctomapFormat::binary_bt ? "# Octomap OcTree binary file\n"
                                                : "# Octomap OcTree file\n")
         << "# (feel free to add / change comments, but leave the first line as it is!)\n"
         << "#\n"
         << "id OcTree\n"
         << "size " << r.nodes << "\n"
         << "res " << map.resolution() << "\n"
         << "data\n";
  const std::string h = header.str();
  out << h;
  out.write(data.data(), static_cast<std::streamsize>(data.size()));
  r.bytes = h.size() + data.size();
  return finish(out, r);
}

}  // namespace cavemap::mapping
