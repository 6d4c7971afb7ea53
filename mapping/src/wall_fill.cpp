#include "cavemap/mapping/wall_fill.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <map>
#include <stdexcept>

#include <fmt/format.h>

#include "cavemap/mapping/fill_layer.hpp"
#include "cavemap/mapping/tunnel_direction.hpp"

namespace cavemap::mapping {

std::string validate(const FillParams& p) {
  const auto finite = [](double v) { return std::isfinite(v); };
  if (!(p.threshold > 0.5 && p.threshold < 1.0)) {
    return fmt::format("threshold {} must be above 0.5 and below 1 (a probability of a wall)",
                       p.threshold);
  }
  if (!(finite(p.cluster_radius_m) && p.cluster_radius_m > 0 && p.cluster_radius_m <= 10)) {
    return fmt::format("cluster_radius_m {} must be in (0, 10]", p.cluster_radius_m);
  }
  if (!(p.cutoff_angle_deg >= 0 && p.cutoff_angle_deg < 90)) {
    return fmt::format("cutoff_angle_deg {} must be in [0, 90)", p.cutoff_angle_deg);
  }
  if (!(finite(p.max_gap_m) && p.max_gap_m > 0 && p.max_gap_m <= 100)) {
    return fmt::format("max_gap_m {} must be in (0, 100]", p.max_gap_m);
  }
  if (p.min_cluster_cells < 1) return "min_cluster_cells must be at least 1";
  if (!(finite(p.confidence_length_m) && p.confidence_length_m > 0)) {
    return fmt::format("confidence_length_m {} must be above 0", p.confidence_length_m);
  }
  if (!(finite(p.segment_length_m) && p.segment_length_m > 0 && p.segment_length_m <= 10000)) {
    return fmt::format("segment_length_m {} must be in (0, 10000]", p.segment_length_m);
  }
  if (p.direction_source == DirectionSource::given) {
    const Vec3 d = p.direction;
    if (!(finite(d.x) && finite(d.y) && finite(d.z)) || norm(d) == 0.0) {
      return "direction must be a non-zero vector";
    }
  }
  return {};
}

namespace {

// The smallest cell value whose probability is at least p.
std::uint8_t value_threshold(const LogOddsScale& scale, double p) {
  for (int v = 128; v < 256; ++v) {
    if (scale.probability(static_cast<std::uint8_t>(v)) >= p) return static_cast<std::uint8_t>(v);
  }
  return 255;
}

}  // namespace

FillResult fill_walls(const MapSnapshot& measured, const FillParams& params,
                      const FillOptions& options) {
  if (const std::string why = validate(params); !why.empty()) throw std::invalid_argument(why);
  if (params.direction_source == DirectionSource::track && options.track.size() < 2) {
    throw std::invalid_argument("direction from the track needs a track of at least two points");
  }
  const auto start = std::chrono::steady_clock::now();
  const double res = measured.resolution();
  const LogOddsScale& scale = measured.scale();
  const fill::LayerFrame frame{params.axis};
  FillResult result{OctreeMap(measured.params()), {}};
  FillStats& st = result.stats;

  // The wall cells, by layer (one pass over the allocated bricks: unknown space costs nothing).
  const std::uint8_t wall = value_threshold(scale, params.threshold);
  std::map<std::int32_t, std::vector<fill::LayerCell>> layers;
  measured.for_each_brick([&](const BrickView<kDefaultBrickLog2>& b) {
    for (int i = 0; i < MapSnapshot::Geometry::kCells; ++i) {
      if (b.cells[i] < wall) continue;
      const CellKey k = MapSnapshot::Geometry::cell_at(b.key, i);
      layers[frame.layer_of(k)].push_back(frame.in_layer(k, b.cells[i]));
    }
  });

  // V*, in the layers' (u, v) cell coordinates.
  fill::DirectionField field;
  const double tile_cells = params.segment_length_m / 2 / res;
  switch (params.direction_source) {
    case DirectionSource::given: {
      const fill::Vec2 in_plane = frame.project(normalized(params.direction));
      // Along the fill axis: no direction in the layers, nothing can be paired.
      field = fill::DirectionField::constant(
          std::hypot(in_plane.u, in_plane.v) < 1e-6 ? fill::Vec2{} : in_plane);
      break;
    }
    case DirectionSource::cells: {
      std::vector<fill::Vec2> points;
      for (const auto& [layer, cells] : layers) {
        for (const fill::LayerCell& c : cells) {
          points.push_back({static_cast<double>(c.u), static_cast<double>(c.v)});
        }
      }
      field = fill::DirectionField::from_points(points, tile_cells);
      break;
    }
    case DirectionSource::track: {
      std::vector<fill::Vec2> track;
      for (const Vec3 p : options.track) {
        const fill::Vec2 q = frame.project(p);
        track.push_back({q.u / res - 0.5, q.v / res - 0.5});  // cell centres are integers
      }
      const auto dense = fill::DirectionField::densify(track, 1.0);
      field = fill::DirectionField::from_points(dense, tile_cells);
      break;
    }
  }
  const fill::DirectionField2D direction = [&field](fill::Vec2 p) { return field.at(p); };

  MapSnapshot::Accessor known = measured.accessor();
  const double radius_cells = params.cluster_radius_m / res;
  const double max_gap_cells = params.max_gap_m / res;
  std::size_t layers_done = 0;
  for (auto& [layer, cells] : layers) {  // bottom to top
    if (options.cancel != nullptr && options.cancel->load(std::memory_order_relaxed)) {
      throw FillCancelled();
    }
    ++st.layers;
    st.wall_cells += cells.size();
    const std::vector<fill::Cluster> clusters =
        fill::cluster_layer(std::move(cells), radius_cells, params.min_cluster_cells, scale);
    st.clusters += clusters.size();
    fill::PairingStats ps;
    const std::vector<fill::Pair> pairs =
        fill::pair_clusters(clusters, direction, params.cutoff_angle_deg, max_gap_cells,
                            options.brute_force_pairing, ps);
    st.pairs += pairs.size();
    st.rejected_angle += ps.rejected_angle;
    st.rejected_taken += ps.rejected_taken;
    st.no_direction += ps.no_direction;
    for (const fill::Pair& pair : pairs) {
      const fill::Cluster& a = clusters[pair.first];
      const fill::Cluster& b = clusters[pair.second];
      for (const fill::RowSpan& row : fill::polygon_rows(fill::pair_corners(a, b))) {
        for (std::int64_t wide = row.lo; wide <= row.hi; ++wide) {  // ends at INT32_MAX too
          const auto u = static_cast<std::int32_t>(wide);
          const CellKey k = frame.key(layer, u, row.v);
          if (known.get(k) != kUnknownCell) {
            ++st.cells_measured_kept;  // measured evidence, free or occupied, wins
            continue;
          }
          const std::uint8_t value = fill::interpolate(
              a, b, {static_cast<double>(u), static_cast<double>(row.v)}, res, params, scale);
          if (value <= kUnknownCell) continue;
          std::uint8_t* cell = result.fill.cell_for_write(k);
          if (*cell == kUnknownCell) ++st.cells_filled;
          *cell = std::max(*cell, value);  // where quadrilaterals overlap, the stronger
        }
      }
    }
    if (options.progress) {
      options.progress(static_cast<double>(++layers_done) / static_cast<double>(layers.size()));
    }
  }
  st.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return result;
}

OctreeMap merge_fill(const MapSnapshot& measured, const MapSnapshot& fill) {
  OctreeMap merged(measured);
  MapSnapshot::Accessor known = measured.accessor();
  fill.for_each_brick([&](const BrickView<kDefaultBrickLog2>& b) {
    for (int i = 0; i < MapSnapshot::Geometry::kCells; ++i) {
      if (b.cells[i] == kUnknownCell) continue;
      const CellKey k = MapSnapshot::Geometry::cell_at(b.key, i);
      if (known.get(k) == kUnknownCell) merged.set(k, b.cells[i]);
    }
  });
  return merged;
}

}  // namespace cavemap::mapping
