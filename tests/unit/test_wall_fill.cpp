// Wall filling (docs/fill.md): clustering (radius, threshold, 8-connectivity), pairing
// (the gorge of thesis Figure 12), the quadrilateral's geometry, both interpolations, V*
// estimated on a curved tunnel, measured cells untouched, and the figures on synthetic tunnels.
#include <algorithm>
#include <cmath>
#include <random>
#include <set>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "cavemap/mapping/fill_config.hpp"
#include "cavemap/mapping/fill_layer.hpp"
#include "cavemap/mapping/map_file.hpp"
#include "cavemap/mapping/tunnel_direction.hpp"
#include "cavemap/mapping/wall_fill.hpp"
#include "fill_worlds.hpp"

namespace cavemap::mapping {
namespace {

using fill::Cluster;
using fill::LayerCell;
using fill::Vec2;

constexpr std::uint8_t kWall = 200;

std::vector<LayerCell> cells(std::initializer_list<std::pair<int, int>> uv,
                             std::uint8_t value = kWall) {
  std::vector<LayerCell> out;
  for (const auto& [u, v] : uv) out.push_back({u, v, value});
  return out;
}

std::size_t count_clusters(std::vector<LayerCell> c, double radius) {
  return fill::cluster_layer(std::move(c), radius, 1, LogOddsScale{}).size();
}

TEST(FillCluster, RadiusJoinsOrSeparatesAGap) {
  // Two cells with one empty cell between them: 2 apart.
  EXPECT_EQ(count_clusters(cells({{0, 0}, {2, 0}}), 1.5), 2U);
  EXPECT_EQ(count_clusters(cells({{0, 0}, {2, 0}}), 2.0), 1U);
  EXPECT_EQ(count_clusters(cells({{0, 0}, {0, 3}}), 2.9), 2U);
  EXPECT_EQ(count_clusters(cells({{0, 0}, {0, 3}}), 3.0), 1U);
}

TEST(FillCluster, EightConnectivityEdgeCases) {
  // Diagonal neighbours: apart at radius 1 (4-connectivity), together at exactly √2.
  EXPECT_EQ(count_clusters(cells({{0, 0}, {1, 1}}), 1.0), 2U);
  EXPECT_EQ(count_clusters(cells({{0, 0}, {1, 1}}), std::sqrt(2.0)), 1U);
  EXPECT_EQ(count_clusters(cells({{0, 0}, {1, -1}}), std::sqrt(2.0)), 1U);  // the other diagonal
  EXPECT_EQ(count_clusters(cells({{0, 0}, {1, 1}}), 1.5), 1U);
  // A knight's move is not 8-connected.
  EXPECT_EQ(count_clusters(cells({{0, 0}, {1, 2}}), 1.5), 2U);
  EXPECT_EQ(count_clusters(cells({{0, 0}, {1, 2}}), std::sqrt(5.0)), 1U);
  // A diagonal staircase is one cluster at 8-connectivity, five at 4-connectivity.
  EXPECT_EQ(count_clusters(cells({{0, 0}, {1, 1}, {2, 2}, {3, 3}, {4, 4}}), 1.5), 1U);
  EXPECT_EQ(count_clusters(cells({{0, 0}, {1, 1}, {2, 2}, {3, 3}, {4, 4}}), 1.0), 5U);
  // Across zero, and a U shape whose arms only meet through the bottom (merged late).
  EXPECT_EQ(count_clusters(cells({{-1, -1}, {0, 0}}), 1.5), 1U);
  EXPECT_EQ(
      count_clusters(cells({{0, 3}, {0, 2}, {0, 1}, {1, 0}, {2, 0}, {3, 1}, {3, 2}, {3, 3}}), 1.5),
      1U);
  // At the edges of the 32-bit lattice: no overflow, no wrap-around.
  EXPECT_EQ(count_clusters(cells({{INT32_MAX, INT32_MAX}, {INT32_MIN, INT32_MIN}}), 1.5), 2U);
  EXPECT_EQ(count_clusters(cells({{INT32_MAX, 0}, {INT32_MAX - 1, 1}}), 1.5), 1U);
}

TEST(FillCluster, CentroidMeanAndMinimumSize) {
  LogOddsScale scale;
  std::vector<LayerCell> c = {
      {0, 0, scale.value_for(0.9)}, {1, 0, scale.value_for(0.7)}, {10, 10, scale.value_for(0.8)}};
  auto clusters = fill::cluster_layer(c, 1.5, 1, scale);
  ASSERT_EQ(clusters.size(), 2U);
  EXPECT_DOUBLE_EQ(clusters[0].centroid.u, 0.5);
  EXPECT_DOUBLE_EQ(clusters[0].centroid.v, 0.0);
  EXPECT_NEAR(clusters[0].mean_probability, 0.8, 0.01);
  EXPECT_EQ(fill::cluster_layer(c, 1.5, 2, scale).size(), 1U);  // the single cell is dropped
}

TEST(FillCluster, ThresholdDecidesWhatIsWall) {
  MapParams mp;
  OctreeMap m(mp);
  // A wall north-south at x = 0, two stations 2 m apart; one weak cell among them.
  for (int z = 0; z < 3; ++z) {
    m.set({0, 0, z}, mp.scale.value_for(0.9));
    m.set({0, 20, z}, mp.scale.value_for(0.9));
    m.set({5, 10, z}, mp.scale.value_for(0.6));
  }
  FillParams p;
  p.direction_source = DirectionSource::given;
  p.threshold = 0.7;
  EXPECT_EQ(fill_walls(m.snapshot(), p).stats.wall_cells, 6U);
  p.threshold = 0.55;
  EXPECT_EQ(fill_walls(m.snapshot(), p).stats.wall_cells, 9U);
}

Cluster blob(double u, double v, double p = 0.9) {
  Cluster c;
  c.cells.push_back({static_cast<std::int32_t>(u), static_cast<std::int32_t>(v), 0});
  c.centroid = {u, v};
  c.mean_probability = p;
  return c;
}

fill::DirectionField2D north() {
  return [](Vec2) { return Vec2{0, 1}; };
}

TEST(FillPairing, GorgeCaseOfFigure12) {
  // Blue at the origin, on the west wall of a gorge running north (V*). Across the gorge, east,
  // is the nearest cluster (green, 6 cells away); the next cluster along the same wall (red) is
  // 20 away; another (green) is 18 north but 15 east, out of line (40°); another straight north
  // but beyond max_gap.
  const std::vector<Cluster> c = {blob(0, 0), blob(6, 0), blob(0, 20), blob(15, 18), blob(0, 80)};
  for (const bool brute : {true, false}) {
    fill::PairingStats st;
    const auto pairs = fill::pair_clusters(c, north(), 25.0, 50.0, brute, st);
    std::set<std::pair<std::size_t, std::size_t>> got;
    for (const auto& p : pairs) got.insert({p.first, p.second});
    EXPECT_TRUE(got.count({0, 2})) << "blue pairs with red, north of it";
    EXPECT_FALSE(got.count({0, 1}) || got.count({1, 0})) << "never across the gorge";
    EXPECT_FALSE(got.count({0, 3}) || got.count({3, 0})) << "never out of line";
    EXPECT_FALSE(got.count({2, 4}) || got.count({4, 2}) || got.count({0, 4}))
        << "never beyond max_gap";
    EXPECT_GE(st.rejected_angle, 2U);
  }
}

TEST(FillPairing, ChainsAlongAWallOnePartnerEachSide) {
  // Five clusters along a wall: four pairs, each cluster joined ahead and behind once; the two
  // walls of the tunnel are never joined although they are nearer than the stations.
  std::vector<Cluster> c;
  for (int i = 0; i < 5; ++i) {
    c.push_back(blob(0, 20.0 * i));
    c.push_back(blob(8, 20.0 * i + 1));
  }
  fill::PairingStats st;
  const auto pairs = fill::pair_clusters(c, north(), 30.0, 45.0, false, st);
  EXPECT_EQ(pairs.size(), 8U);
  for (const auto& p : pairs) {
    EXPECT_EQ(p.first % 2, p.second % 2) << "same wall";
    EXPECT_EQ(p.second, p.first + 2) << "next station, ahead along V*";
  }
  EXPECT_GT(st.rejected_taken, 0U) << "the station after next is within the gap, but taken";
}

TEST(FillPairing, GridSearchMatchesBruteForce) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> pos(-200, 200);
  std::vector<Cluster> c;
  for (int i = 0; i < 300; ++i) c.push_back(blob(std::round(pos(rng)), std::round(pos(rng))));
  const fill::DirectionField2D diagonal = [](Vec2 p) {
    return Vec2{std::cos(p.u / 100), std::sin(p.u / 100)};
  };
  fill::PairingStats a, b;
  const auto grid = fill::pair_clusters(c, diagonal, 30, 40, false, a);
  const auto brute = fill::pair_clusters(c, diagonal, 30, 40, true, b);
  ASSERT_EQ(grid.size(), brute.size());
  for (std::size_t i = 0; i < grid.size(); ++i) {
    EXPECT_EQ(grid[i].first, brute[i].first);
    EXPECT_EQ(grid[i].second, brute[i].second);
  }
  EXPECT_GT(grid.size(), 10U);
}

TEST(FillPairing, NoDirectionNoPairs) {
  const std::vector<Cluster> c = {blob(0, 0), blob(0, 10)};
  fill::PairingStats st;
  EXPECT_TRUE(fill::pair_clusters(
                  c, [](Vec2) { return Vec2{}; }, 25, 50, false, st)
                  .empty());
  EXPECT_EQ(st.no_direction, 1U);
}

Cluster segment(int u, int v0, int v1) {
  Cluster c;
  for (int v = v0; v <= v1; ++v) c.cells.push_back({u, v, kWall});
  c.centroid = {static_cast<double>(u), (v0 + v1) / 2.0};
  c.mean_probability = 0.9;
  return c;
}

TEST(FillQuad, CornersAreTheExtremesAcrossThePair) {
  // Figure 13 with the slip fixed: the corners are the clusters' extreme cells across V.
  const Cluster a = segment(0, 0, 4), b = segment(10, 2, 8);
  const auto k = fill::pair_corners(a, b);
  ASSERT_EQ(k.size(), 4U);
  // V points east (+u); across it is +v ... up to the pair's slight slope.
  const std::set<std::pair<double, double>> corners = {
      {k[0].u, k[0].v}, {k[1].u, k[1].v}, {k[2].u, k[2].v}, {k[3].u, k[3].v}};
  const std::set<std::pair<double, double>> want = {{0, 0}, {0, 4}, {10, 2}, {10, 8}};
  EXPECT_EQ(corners, want);
}

TEST(FillQuad, TrapezoidCellsExactly) {
  // Corners (0,0), (0,4), (10,8), (10,2): at u the polygon spans v ∈ [0.2u, 4 + 0.4u]. A cell
  // square meets it when [v − ½, v + ½] overlaps that span somewhere across [u − ½, u + ½].
  const std::vector<Vec2> quad = {{0, 4}, {10, 8}, {10, 2}, {0, 0}};
  std::set<std::pair<int, int>> got;
  fill::for_each_cell_in_polygon(quad, [&](int u, int v) { got.insert({u, v}); });
  std::set<std::pair<int, int>> want;
  for (int u = -1; u <= 11; ++u) {
    for (int v = -2; v <= 10; ++v) {
      const double u0 = std::max(u - 0.5, 0.0), u1 = std::min(u + 0.5, 10.0);
      if (u0 >= u1) continue;
      // Over the square's u range the polygon spans [0.2·u0, 4 + 0.4·u1] at its widest.
      if (v - 0.5 < 4 + 0.4 * u1 && v + 0.5 > 0.2 * u0) want.insert({u, v});
    }
  }
  EXPECT_EQ(got, want);
  EXPECT_TRUE(got.count({5, 3}));
  EXPECT_FALSE(got.count({5, 7}));
}

TEST(FillQuad, DegenerateQuadIsAConnectedLine) {
  // Single-cell clusters: the quadrilateral is a segment; its cells still join the two ends.
  for (const auto& [du, dv] :
       std::vector<std::pair<int, int>>{{10, 0}, {0, 10}, {7, 3}, {5, 5}, {-6, 9}}) {
    std::vector<std::pair<int, int>> line;
    fill::for_each_cell_in_polygon({{0, 0}, {static_cast<double>(du), static_cast<double>(dv)}},
                                   [&](int u, int v) {
                                     line.push_back({u, v});
                                   });
    std::set<std::pair<int, int>> set(line.begin(), line.end());
    EXPECT_TRUE(set.count({0, 0}) && set.count({du, dv})) << du << "," << dv;
    // Connected (8-neighbours): grow from one end.
    std::set<std::pair<int, int>> seen = {{0, 0}}, todo = {{0, 0}};
    while (!todo.empty()) {
      const auto c = *todo.begin();
      todo.erase(todo.begin());
      for (int a = -1; a <= 1; ++a) {
        for (int b = -1; b <= 1; ++b) {
          const std::pair<int, int> n{c.first + a, c.second + b};
          if (set.count(n) && seen.insert(n).second) todo.insert(n);
        }
      }
    }
    EXPECT_EQ(seen.size(), set.size()) << du << "," << dv;
    // And thin: no more cells than a supercover line.
    EXPECT_LE(set.size(), static_cast<std::size_t>(std::abs(du) + std::abs(dv) + 1));
  }
  // At the edge of the lattice the rows end there (no overflow of the loop counters).
  std::vector<std::pair<int, int>> edge;
  fill::for_each_cell_in_polygon({{INT32_MAX - 2.0, INT32_MAX - 0.0}, {INT32_MAX, INT32_MAX - 2.0}},
                                 [&](int u, int v) {
                                   edge.push_back({u, v});
                                 });
  EXPECT_EQ(edge.size(), 3U);
  // A single point is its cell.
  std::vector<std::pair<int, int>> one;
  fill::for_each_cell_in_polygon({{3, -4}}, [&](int u, int v) { one.push_back({u, v}); });
  EXPECT_EQ(one, (std::vector<std::pair<int, int>>{{3, -4}}));
}

TEST(FillQuad, RandomPolygonsCoverEveryInsidePoint) {
  // Completeness: every sampled point inside a random quadrilateral's hull is in a listed cell.
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> pos(-20, 20);
  for (int trial = 0; trial < 200; ++trial) {
    std::vector<Vec2> q;
    for (int i = 0; i < 4; ++i) q.push_back({std::round(pos(rng)), std::round(pos(rng))});
    std::set<std::pair<int, int>> got;
    fill::for_each_cell_in_polygon(q, [&](int u, int v) { got.insert({u, v}); });
    // Points inside a triangle of the corners are inside the hull.
    std::uniform_real_distribution<double> w(0, 1);
    for (int s = 0; s < 200; ++s) {
      double a = w(rng), b = w(rng);
      if (a + b > 1) a = 1 - a, b = 1 - b;
      const Vec2 p = q[0] + (q[1] - q[0]) * a + (q[2] - q[0]) * b;
      const std::pair<int, int> cell{static_cast<int>(std::floor(p.u + 0.5)),
                                     static_cast<int>(std::floor(p.v + 0.5))};
      ASSERT_TRUE(got.count(cell)) << trial << ": " << p.u << "," << p.v;
    }
  }
}

TEST(FillInterpolation, LinearDoesNotHalve) {
  LogOddsScale scale;
  FillParams p;
  p.interpolation = FillInterpolation::linear;
  const Cluster a = blob(0, 0, 0.9), b = blob(20, 0, 0.7);
  EXPECT_EQ(fill::interpolate(a, b, {0, 0}, 0.1, p, scale), scale.value_for(0.9));
  EXPECT_EQ(fill::interpolate(a, b, {20, 0}, 0.1, p, scale), scale.value_for(0.7));
  EXPECT_EQ(fill::interpolate(a, b, {10, 3}, 0.1, p, scale), scale.value_for(0.8));
  EXPECT_EQ(fill::interpolate(a, b, {5, 0}, 0.1, p, scale), scale.value_for(0.85));
  // The thesis's "/2" would give p = 0.4 mid-gap: free space, not a wall.
  EXPECT_GT(scale.probability(fill::interpolate(a, b, {10, 0}, 0.1, p, scale)), 0.79);
  // Beyond the ends: clamped to the nearer cluster.
  EXPECT_EQ(fill::interpolate(a, b, {-5, 0}, 0.1, p, scale), scale.value_for(0.9));
}

TEST(FillInterpolation, ConfidenceIsLowerMidGap) {
  LogOddsScale scale;
  FillParams p;
  p.interpolation = FillInterpolation::confidence;
  p.confidence_length_m = 1.0;
  const Cluster a = blob(0, 0, 0.9), b = blob(40, 0, 0.9);  // 4 m apart at 0.1 m
  const auto at = [&](double u) { return fill::interpolate(a, b, {u, 0}, 0.1, p, scale); };
  EXPECT_EQ(at(0), scale.value_for(0.9));  // at a cluster: its own value
  EXPECT_LT(at(20), at(10));
  EXPECT_LT(at(10), at(0));
  EXPECT_EQ(at(10), at(30));        // symmetric
  EXPECT_GT(at(20), kUnknownCell);  // still evidence of a wall, only weaker
  // Mid-gap, 2 m from either: log-odds scaled by exp(−2).
  const double lo = scale.log_odds(scale.value_for(0.9)) * std::exp(-2.0);
  EXPECT_NEAR(scale.log_odds(at(20)), lo, scale.step);
}

// Two stations of a tunnel running north: west wall at x = 0, east wall at x = 30 (cells),
// stations at y = 0 and y = 20, z from 0 to 4; inside the station planes, free cells.
OctreeMap two_stations(MapParams mp = {}) {
  OctreeMap m(mp);
  for (int z = 0; z < 5; ++z) {
    for (const int y : {0, 20}) {
      for (int x = 1; x < 30; ++x) m.set({x, y, z}, mp.scale.value_for(0.3));
      m.set({0, y, z}, mp.scale.value_for(0.9));
      m.set({30, y, z}, mp.scale.value_for(0.9));
    }
  }
  return m;
}

TEST(FillWalls, FillsBetweenStationsAndNeverAcross) {
  OctreeMap m = two_stations();
  FillParams p;
  p.direction_source = DirectionSource::given;
  p.direction = {0, 1, 0};
  const FillResult r = fill_walls(m.snapshot(), p);
  EXPECT_EQ(r.stats.layers, 5U);
  EXPECT_EQ(r.stats.pairs, 10U);  // each wall, each layer
  EXPECT_EQ(r.stats.cells_filled, 2U * 5 * 19);
  for (int z = 0; z < 5; ++z) {
    for (int y = 1; y < 20; ++y) {
      EXPECT_EQ(r.fill.get({0, y, z}), m.scale().value_for(0.9));
      EXPECT_EQ(r.fill.get({30, y, z}), m.scale().value_for(0.9));
      EXPECT_EQ(r.fill.get({15, y, z}), kUnknownCell) << "nothing across the tunnel";
    }
  }
}

TEST(FillWalls, MeasuredCellsUntouched) {
  OctreeMap m = two_stations();
  // A measured cell in the middle of the west wall's gap: free, and one occupied.
  m.set({0, 10, 2}, m.scale().value_for(0.2));
  m.set({0, 12, 2}, m.scale().value_for(0.6));  // below the threshold: not a cluster
  const MapSnapshot snap = m.snapshot();
  const std::vector<std::uint8_t> before = encode_map(snap);
  FillParams p;
  p.direction_source = DirectionSource::given;
  const FillResult r = fill_walls(snap, p);
  EXPECT_EQ(encode_map(snap), before) << "the snapshot never changes";
  EXPECT_EQ(r.fill.get({0, 10, 2}), kUnknownCell);
  EXPECT_EQ(r.fill.get({0, 12, 2}), kUnknownCell);
  // The two above, and the clusters' own cells at the quadrilaterals' ends (2 walls × 5 layers ×
  // 2 stations): measured, so kept.
  EXPECT_EQ(r.stats.cells_measured_kept, 2U + 20U);
  // No filled cell anywhere the measured map knows.
  auto known = snap.accessor();
  std::uint64_t filled = 0;
  r.fill.for_each_brick([&](const BrickView<kDefaultBrickLog2>& b) {
    for (int i = 0; i < MapSnapshot::Geometry::kCells; ++i) {
      if (b.cells[i] == kUnknownCell) continue;
      ++filled;
      EXPECT_EQ(known.get(MapSnapshot::Geometry::cell_at(b.key, i)), kUnknownCell);
    }
  });
  EXPECT_EQ(filled, r.stats.cells_filled);
  // The merge keeps every measured cell as it was and adds the filled ones.
  OctreeMap fill_map = r.fill;
  OctreeMap merged = merge_fill(snap, fill_map.snapshot());
  EXPECT_EQ(merged.get({0, 10, 2}), m.scale().value_for(0.2));
  EXPECT_EQ(merged.get({0, 5, 2}), m.scale().value_for(0.9));
  EXPECT_EQ(merged.get({5, 0, 2}), m.scale().value_for(0.3));
}

TEST(FillWalls, AxisChoosesTheLayers) {
  // The same two stations with y and z swapped, filled in layers across y: same cells.
  OctreeMap m = two_stations();
  const MapSnapshot s = m.snapshot();
  OctreeMap swapped;
  s.for_each_brick([&](const BrickView<kDefaultBrickLog2>& b) {
    for (int i = 0; i < MapSnapshot::Geometry::kCells; ++i) {
      if (b.cells[i] == kUnknownCell) continue;
      const CellKey k = MapSnapshot::Geometry::cell_at(b.key, i);
      swapped.set({k.x, k.z, k.y}, b.cells[i]);
    }
  });
  FillParams p;
  p.direction_source = DirectionSource::given;
  p.direction = {0, 1, 0};
  const FillResult a = fill_walls(s, p);
  p.axis = FillAxis::y;
  p.direction = {0, 0, 1};
  const FillResult b = fill_walls(swapped.snapshot(), p);
  EXPECT_EQ(a.stats.cells_filled, b.stats.cells_filled);
  EXPECT_EQ(b.fill.get({0, 3, 10}), a.fill.get({0, 10, 3}));
  EXPECT_NE(b.fill.get({0, 3, 10}), kUnknownCell);
  // V* along the layers' axis: nothing can be paired.
  p.direction = {0, 1, 0};
  const FillResult c = fill_walls(swapped.snapshot(), p);
  EXPECT_EQ(c.stats.pairs, 0U);
  EXPECT_GT(c.stats.no_direction, 0U);
}

TEST(FillWalls, AtTheEdgeOfTheKeySpace) {
  // A wall along the last column of cells: filled up to INT32_MAX, nothing wraps.
  OctreeMap m;
  const std::uint8_t wall = m.scale().value_for(0.9);
  m.set({INT32_MAX, INT32_MAX - 20, 0}, wall);
  m.set({INT32_MAX, INT32_MAX, 0}, wall);
  FillParams p;
  p.direction_source = DirectionSource::given;
  const FillResult r = fill_walls(m.snapshot(), p);
  EXPECT_EQ(r.stats.pairs, 1U);
  EXPECT_EQ(r.stats.cells_filled, 19U);
  EXPECT_EQ(r.fill.get({INT32_MAX, INT32_MAX - 1, 0}), wall);
}

TEST(FillWalls, ErrorsAndCancel) {
  OctreeMap m = two_stations();
  FillParams p;
  p.threshold = 0.4;
  EXPECT_THROW((void)fill_walls(m.snapshot(), p), std::invalid_argument);
  p = {};
  p.direction_source = DirectionSource::track;
  EXPECT_THROW((void)fill_walls(m.snapshot(), p), std::invalid_argument);
  p = {};
  std::atomic<bool> cancel{true};
  FillOptions o;
  o.cancel = &cancel;
  EXPECT_THROW((void)fill_walls(m.snapshot(), p, o), FillCancelled);
  // An empty map fills nothing: no layers, no walls, no cell in the fill layer.
  FillResult empty = fill_walls(OctreeMap().snapshot(), p);
  EXPECT_EQ(empty.stats.layers, 0u);
  EXPECT_EQ(empty.stats.wall_cells, 0u);
  EXPECT_EQ(empty.stats.pairs, 0u);
  EXPECT_EQ(empty.stats.cells_filled, 0u);
  EXPECT_EQ(empty.fill.snapshot().stats(true).known_cells, 0u);
  EXPECT_EQ(empty.fill.snapshot().stats(true).bricks, 0u);
}

double angle_deg(Vec2 a, Vec2 b) {
  const double c = std::abs(fill::dot(a, b)) / (std::hypot(a.u, a.v) * std::hypot(b.u, b.v));
  return std::acos(std::min(1.0, c)) * 180 / std::numbers::pi;
}

TEST(FillDirection, CurvedTunnelEstimatedPerSegment) {
  // A 90° bend of radius 25 m, 4 m wide, surveyed every 2 m: V* from the occupied cells and from
  // the track follows the tunnel within 15° everywhere along the centreline (the single principal
  // axis of the whole tunnel is 45° off on both legs).
  const test::TunnelWorld w = test::bend(30, 25, 4, 3);
  test::SurveyParams sp;
  const test::SyntheticSurvey s = survey(w, sp);
  const double res = sp.resolution_m;
  std::vector<Vec2> wall_points;
  OctreeMap measured = s.measured;
  measured.snapshot().for_each_brick([&](const BrickView<kDefaultBrickLog2>& b) {
    for (int i = 0; i < MapSnapshot::Geometry::kCells; ++i) {
      if (b.cells[i] < 160) continue;
      const CellKey k = MapSnapshot::Geometry::cell_at(b.key, i);
      wall_points.push_back({static_cast<double>(k.x), static_cast<double>(k.y)});
    }
  });
  std::vector<Vec2> track;
  for (const Vec3 t : s.track) track.push_back({t.x / res - 0.5, t.y / res - 0.5});
  const double tile = 12.0 / 2 / res;
  const auto from_cells = fill::DirectionField::from_points(wall_points, tile);
  const auto from_track =
      fill::DirectionField::from_points(fill::DirectionField::densify(track, 1.0), tile);
  double worst_cells = 0, worst_track = 0;
  for (std::size_t i = 0; i < w.centre.size(); i += 40) {
    const Vec2 at{w.centre[i].x / res, w.centre[i].y / res};
    const Vec2 truth{w.tangent[i].x, w.tangent[i].y};
    worst_cells = std::max(worst_cells, angle_deg(from_cells.at(at), truth));
    worst_track = std::max(worst_track, angle_deg(from_track.at(at), truth));
  }
  EXPECT_LT(worst_cells, 15.0);
  EXPECT_LT(worst_track, 15.0);
  const auto global = fill::DirectionField::from_points(wall_points, 1e6);
  EXPECT_GT(angle_deg(global.at({0, 100}), {0, 1}), 30.0);
}

TEST(FillDirection, DensifyIsBounded) {
  const std::vector<Vec2> wild = {{0, 0}, {1e300, 0}, {0, 0}};
  EXPECT_LE(fill::DirectionField::densify(wild, 1.0).size(), 3U * 65536U);
  EXPECT_EQ(fill::DirectionField::densify(std::vector<Vec2>{{0, 0}, {10, 0}}, 1.0).size(), 11U);
}

// The figures' shape, as tests (the numbers are in docs/fill.md, from cavemap-bench).
struct Scored {
  test::FillScore score;
  FillStats stats;
};
Scored run(const test::TunnelWorld& w, FillParams p, const test::SurveyParams& sp = {}) {
  const test::SyntheticSurvey s = survey(w, sp);
  OctreeMap measured = s.measured;
  FillOptions o;
  o.track = s.track;
  FillResult r = fill_walls(measured.snapshot(), p, o);
  return {test::score(s, r.fill.snapshot(), p.threshold), r.stats};
}

TEST(FillFigures, CorridorAndCanyonWallsAreFilled) {
  FillParams p;
  p.direction_source = DirectionSource::given;
  for (const auto& w : {test::corridor(20, 4, 3), test::canyon(20, 1.2, 6)}) {
    const Scored r = run(w, p);
    EXPECT_LT(r.score.coverage_before, 0.15) << w.name;
    EXPECT_GT(r.score.coverage_after, 0.95) << w.name;
    EXPECT_LT(r.score.false_fill_rate, 0.01) << w.name;
  }
}

TEST(FillFigures, BendNeedsTheEstimatedDirection) {
  const test::TunnelWorld w = test::bend(20, 15, 4, 3);
  FillParams given;
  given.direction_source = DirectionSource::given;
  given.direction = {0, 1, 0};  // the first leg's direction, for the whole bend
  FillParams cells;
  cells.direction_source = DirectionSource::cells;
  FillParams track;
  track.direction_source = DirectionSource::track;
  const Scored g = run(w, given), c = run(w, cells), t = run(w, track);
  EXPECT_LT(g.score.coverage_after, 0.8);
  EXPECT_GT(c.score.coverage_after, 0.9);
  EXPECT_GT(t.score.coverage_after, 0.9);
  EXPECT_LT(c.score.false_fill_rate, 0.02);
  EXPECT_LT(t.score.false_fill_rate, 0.02);
}

TEST(FillFigures, ConfidenceTradesCoverageForHonesty) {
  const test::TunnelWorld w = test::corridor(20, 4, 3);
  test::SurveyParams sp;
  sp.spacing_m = 4.0;
  FillParams lin;
  lin.direction_source = DirectionSource::given;
  FillParams conf = lin;
  conf.interpolation = FillInterpolation::confidence;
  const Scored a = run(w, lin, sp), b = run(w, conf, sp);
  EXPECT_EQ(a.score.filled, b.score.filled);  // the same cells, weaker mid-gap
  EXPECT_GT(a.score.coverage_after, b.score.coverage_after);
  EXPECT_NEAR(a.score.coverage_any, b.score.coverage_any, 1e-9);
}

TEST(FillConfig, ParsesEveryKeyAndNamesBadOnes) {
  auto p = parse_fill_params_json(
      R"({"axis":"x","threshold":0.8,"cluster_radius_m":0.3,"cutoff_angle_deg":10,
          "max_gap_m":3,"min_cluster_cells":2,"interpolation":"confidence",
          "confidence_length_m":2,"direction":[1,0,0],"segment_length_m":20})");
  ASSERT_TRUE(p) << p.error();
  EXPECT_EQ(p->axis, FillAxis::x);
  EXPECT_EQ(p->threshold, 0.8);
  EXPECT_EQ(p->cluster_radius_m, 0.3);
  EXPECT_EQ(p->cutoff_angle_deg, 10);
  EXPECT_EQ(p->max_gap_m, 3);
  EXPECT_EQ(p->min_cluster_cells, 2U);
  EXPECT_EQ(p->interpolation, FillInterpolation::confidence);
  EXPECT_EQ(p->confidence_length_m, 2);
  EXPECT_EQ(p->direction_source, DirectionSource::given);
  EXPECT_EQ(p->direction, (Vec3{1, 0, 0}));
  EXPECT_EQ(p->segment_length_m, 20);
  // to_json says what parse reads.
  EXPECT_EQ(parse_fill_params_value(to_json(*p)).value(), *p);
  EXPECT_EQ(parse_fill_params_value(to_json(FillParams{})).value(), FillParams{});
  // Only what is given changes.
  FillParams base;
  base.max_gap_m = 7;
  auto q = parse_fill_params_json(R"({"threshold":0.9})", base);
  ASSERT_TRUE(q);
  EXPECT_EQ(q->max_gap_m, 7);
  EXPECT_EQ(parse_fill_params_json("{}").value(), FillParams{});
  const auto error = [](std::string_view text) {
    auto r = parse_fill_params_json(text);
    EXPECT_FALSE(r) << text;
    return r ? std::string() : r.error();
  };
  EXPECT_NE(error(R"({"threshold":0.4})").find("params.threshold"), std::string::npos);
  EXPECT_NE(error(R"({"threshold":"high"})").find("params.threshold"), std::string::npos);
  EXPECT_NE(error(R"({"axis":"w"})").find("params.axis"), std::string::npos);
  EXPECT_NE(error(R"({"direction":[0,0,0]})").find("params.direction"), std::string::npos);
  EXPECT_NE(error(R"({"direction":[1,2]})").find("params.direction"), std::string::npos);
  EXPECT_NE(error(R"({"direction":"track"})").find("params.direction"), std::string::npos);
  EXPECT_NE(error(R"({"direction":"north"})").find("params.direction"), std::string::npos);
  EXPECT_NE(error(R"({"thresold":0.8})").find("thresold"), std::string::npos);
  EXPECT_NE(error(R"({"max_gap_m":1e400})").find("JSON"), std::string::npos);
  EXPECT_NE(error("[1]").find("object"), std::string::npos);
  EXPECT_NE(error("{").find("JSON"), std::string::npos);
}

}  // namespace
}  // namespace cavemap::mapping
