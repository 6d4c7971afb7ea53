// The localisation filter (mapping/localise, docs/localisation.md) on small synthetic scenes: a
// walled room and a straight tunnel of vertical walls, pinged by a horizontal head whose echoes
// are computed from the walls. The maps are built by the fan model, as the daemon builds them.

#include <cmath>
#include <cstdint>
#include <limits>
#include <numbers>
#include <optional>
#include <stdexcept>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "cavemap/mapping/head_geometry.hpp"
#include "cavemap/mapping/localise/localise_config.hpp"
#include "cavemap/mapping/localise/localiser.hpp"
#include "cavemap/mapping/localise/pose_offset.hpp"
#include "cavemap/mapping/localise/scan_graph.hpp"
#include "cavemap/mapping/map_config.hpp"
#include "cavemap/mapping/octree_map.hpp"
#include "cavemap/mapping/sonar_model.hpp"
#include "cavemap/protocol/common/config_reader.hpp"
#include "cavemap/protocol/seanet/message.hpp"

namespace cavemap::mapping::localise {
namespace {

constexpr double kBinM = 0.1;
constexpr std::size_t kBins = 120;            // 12 m
constexpr int kStepUnits = 32;                // 1.8° a ping: 200 pings a turn
constexpr std::int64_t kPingNs = 78'125'000;  // 12.8 pings/s
constexpr int kPingsPerScan = protocol::seanet::kBearingUnitsPerTurn / kStepUnits;

// Vertical walls: x = x_min and x = x_max always, y = y_min and y = y_max when `closed`.
struct Walls {
  double x_min = -5.0, x_max = 6.0, y_min = -4.0, y_max = 7.0;
  bool closed = true;
  // A pillar: a vertical square column [px ± half] × [py ± half], so that the room is not
  // symmetric.
  double px = 2.0, py = 3.0, half = 0.6;
  bool pillar = true;

  // The range along the horizontal part of d from o to the first wall (infinity: none).
  [[nodiscard]] double range(Vec3 o, Vec3 d) const {
    const double h = std::hypot(d.x, d.y);
    if (h < 1e-9) return std::numeric_limits<double>::infinity();
    const double dx = d.x / h, dy = d.y / h;
    double best = std::numeric_limits<double>::infinity();
    const auto plane = [&](double p, double v, double dv) {
      if (std::abs(dv) < 1e-12) return;
      const double t = (p - v) / dv;
      if (t > 1e-9) best = std::min(best, t);
    };
    plane(x_min, o.x, dx);
    plane(x_max, o.x, dx);
    if (closed) {
      plane(y_min, o.y, dy);
      plane(y_max, o.y, dy);
    }
    if (pillar) {
      // Slab intersection with the column's square.
      double t0 = 0.0, t1 = std::numeric_limits<double>::infinity();
      const double lo[2] = {px - half, py - half}, hi[2] = {px + half, py + half};
      const double p[2] = {o.x, o.y}, v[2] = {dx, dy};
      bool hit = true;
      for (int a = 0; a < 2 && hit; ++a) {
        if (std::abs(v[a]) < 1e-12) {
          hit = p[a] >= lo[a] && p[a] <= hi[a];
        } else {
          double ta = (lo[a] - p[a]) / v[a], tb = (hi[a] - p[a]) / v[a];
          if (ta > tb) std::swap(ta, tb);
          t0 = std::max(t0, ta);
          t1 = std::min(t1, tb);
          hit = t0 <= t1;
        }
      }
      if (hit && t0 > 1e-9) best = std::min(best, t0);
    }
    return best;
  }
};

// A straight tunnel along y, 6 m wide, with nothing on its walls: the walls fix a position across
// it, nothing fixes one along it.
Walls featureless_tunnel() {
  Walls tunnel;
  tunnel.closed = false;
  tunnel.pillar = false;
  tunnel.x_min = -3.0;
  tunnel.x_max = 3.0;
  return tunnel;
}

// The scene's echoes for the beam at the ROV's true pose: a faint background, a strong return
// of three bins at the wall, then the wall's shadow.
std::vector<std::uint8_t> echoes(const Walls& walls, const Beam& beam) {
  std::vector<std::uint8_t> bins(kBins, 8);
  const double r = walls.range(beam.origin, beam.direction);
  if (!std::isfinite(r)) return bins;
  const auto first = static_cast<std::size_t>(r / kBinM);
  for (std::size_t i = first; i < bins.size(); ++i) bins[i] = i < first + 3 ? 200 : 2;
  return bins;
}

MapConfig scene_map_config() {
  MapConfig c;
  // No background to learn: the scene's is flat and known.
  c.beam.fan.detection.adaptive = false;
  // The filter's bounds below were measured on maps whose arc lies at the return's centre of
  // power. With the fan model's default offset (half a pulse nearer, which the likelihood
  // takes over: PingLikelihood.ReadsTheReturnWhereTheFanModelPutsTheWall) the tunnel test still
  // passes but the pull test recovers the heading to 2.9° instead of under 2°: the filter does
  // not yet improve on the raw pose (docs/localisation.md), so its bounds stay on offset 0.
  c.beam.fan.arc_offset_m = 0.0;
  return c;
}

protocol::SonarMounting horizontal_head() {
  return {};
}

// A ping the pose estimator placed at `placed`, its echoes from `truth`.
struct Ping {
  PlacedRay ray;
  pose::RovState state;
};

Ping ping(const Walls& walls, const BodyPose& truth, const BodyPose& placed, int index,
          double sigma_h_m, double sigma_heading_deg) {
  const auto bearing =
      static_cast<std::uint16_t>((protocol::seanet::kBearingAhead + index * kStepUnits) %
                                 protocol::seanet::kBearingUnitsPerTurn);
  const Beam true_beam = beam_of(truth, horizontal_head(), bearing);
  const Beam placed_beam = beam_of(placed, horizontal_head(), bearing);
  Ping p;
  p.ray.time_ns = 1'700'000'000'000'000'000 + index * kPingNs;
  p.ray.origin = placed_beam.origin;
  p.ray.direction = placed_beam.direction;
  p.ray.plane_normal = placed_beam.plane_normal;
  p.ray.bin_length_m = kBinM;
  p.ray.intensities = echoes(walls, true_beam);
  p.ray.water_surface_z = 0.0;
  p.state.t_ns = 5'000'000'000 + index * kPingNs;
  p.state.position = placed.position;
  p.state.heading_deg = placed.heading_deg;
  p.state.sigma_horizontal_m = sigma_h_m;
  p.state.sigma_vertical_m = 0.1;
  p.state.sigma_heading_deg = sigma_heading_deg;
  return p;
}

// A map of `scans` full turns from each of `stations`, every ping placed at the true pose.
OctreeMap survey_map(const Walls& walls, const std::vector<BodyPose>& stations, int scans) {
  const MapConfig config = scene_map_config();
  OctreeMap map(config.map_params());
  SonarModel model(config.beam, map.scale(), map.resolution());
  int index = 0;
  for (const BodyPose& at : stations) {
    for (int i = 0; i < scans * kPingsPerScan; ++i) {
      model.integrate_into(ping(walls, at, at, index++, 0.0, 0.0).ray, map);
    }
  }
  return map;
}

LocaliseConfig filter_config(std::uint32_t particles, std::uint64_t seed = 7) {
  LocaliseConfig c;
  c.particles = particles;
  c.seed = seed;
  follow_sensor_model(c.likelihood, scene_map_config().beam);
  return c;
}

// The filter with its particles' maps built by the scene's fan model.
struct Filter {
  explicit Filter(const LocaliseConfig& config)
      : map_config(scene_map_config()),
        model(map_config.beam, map_config.map_params().scale, map_config.resolution_m),
        localiser(
            config,
            [this](const PlacedRay& ray, OctreeMap& map) { return model.integrate_into(ray, map); },
            map_config.map_params()) {}
  MapConfig map_config;
  SonarModel model;
  Localiser localiser;
};

double heading_error(double a, double b) {
  return std::abs(std::fmod(a - b + 540.0, 360.0) - 180.0);
}

const std::vector<BodyPose> kRoomStations = {{{0.0, 0.0, -2.0}, 0.0, 0.0, 0.0},
                                             {{-2.0, 4.0, -2.0}, 40.0, 0.0, 0.0}};

// The ROV landed at a new place in a room already mapped, its estimated pose 1 m and 5° off
// (the GPS and the compass of a new dive): the filter pulls the pose back onto the map.
TEST(Localiser, PullsAnOffsetStartBackOntoTheMap) {
  const Walls room;
  OctreeMap map = survey_map(room, kRoomStations, 2);
  Filter f(filter_config(100));
  f.localiser.start_from(map.snapshot());

  const BodyPose truth{{1.0, 1.0, -2.0}, 20.0, 0.0, 0.0};
  const BodyPose placed{{1.0 + 0.6, 1.0 - 0.8, -2.0}, 25.0, 0.0, 0.0};  // 1 m and 5° off
  LocaliserEstimate last;
  constexpr int kScans = 3;
  double worst_last_scan = 0.0;
  for (int i = 0; i < kScans * kPingsPerScan; ++i) {
    const Ping p = ping(room, truth, placed, i, 1.0, 5.0);
    last = f.localiser.on_ray(p.ray, p.state);
    if (i >= (kScans - 1) * kPingsPerScan) {
      worst_last_scan =
          std::max(worst_last_scan, std::hypot(last.corrected.position.x - truth.position.x,
                                               last.corrected.position.y - truth.position.y));
    }
  }
  const double error = std::hypot(last.corrected.position.x - truth.position.x,
                                  last.corrected.position.y - truth.position.y);
  // Per ping the estimate jitters by a few tenths (each ping weighs one direction only).
  EXPECT_LT(error, 0.3) << "offset " << last.offset.shift.x << ", " << last.offset.shift.y;
  EXPECT_LT(worst_last_scan, 0.5);
  // Of the 5° start: measured 1.0–1.6° after three scans (a ping without a return carves only
  // 3 m of water, so the heading is pinned by the walls' returns alone).
  EXPECT_LT(heading_error(last.corrected.heading_deg, truth.heading_deg), 2.0);
  EXPECT_LT(last.spread_horizontal_m, 0.3);
  EXPECT_GT(f.localiser.stats().weighed, 0U);
  EXPECT_GT(f.localiser.stats().resamplings, 0U);
}

// The same start, but with the correction's prior too narrow to reach the truth: a sanity check
// that the pull comes from the map, not from the prior.
TEST(Localiser, WithoutMapMatchingTheOffsetStays) {
  const Walls room;
  OctreeMap map = survey_map(room, kRoomStations, 2);
  LocaliseConfig c = filter_config(30);
  c.match = MatchScans::none;
  Filter f(c);
  f.localiser.start_from(map.snapshot());
  const BodyPose truth{{1.0, 1.0, -2.0}, 20.0, 0.0, 0.0};
  const BodyPose placed{{1.6, 0.2, -2.0}, 25.0, 0.0, 0.0};
  LocaliserEstimate last;
  for (int i = 0; i < kPingsPerScan; ++i) {
    const Ping p = ping(room, truth, placed, i, 1.0, 5.0);
    last = f.localiser.on_ray(p.ray, p.state);
  }
  EXPECT_GT(std::hypot(last.corrected.position.x - truth.position.x,
                       last.corrected.position.y - truth.position.y),
            0.6);
  EXPECT_EQ(f.localiser.stats().weighed, 0U);
}

// A straight tunnel seen from inside: its walls fix the ROV across the tunnel, nothing fixes it
// along. There the correction must stay at its prior (zero mean, the prior's spread), neither
// drifting nor collapsing onto a guess, while the cross-tunnel error is corrected.
TEST(Localiser, StaysAtThePriorAlongAFeaturelessTunnel) {
  const Walls tunnel = featureless_tunnel();
  // Mapped along its length, so that no stretch of it is better known than another.
  std::vector<BodyPose> stations;
  for (double y = -12.0; y <= 16.0; y += 4.0) stations.push_back({{0.0, y, -2.0}, 0.0, 0.0, 0.0});
  OctreeMap map = survey_map(tunnel, stations, 1);
  Filter f(filter_config(100));
  f.localiser.start_from(map.snapshot());
  const BodyPose truth{{0.0, 2.0, -2.0}, 0.0, 0.0, 0.0};
  const BodyPose placed{{0.5, 2.0, -2.0}, 0.0, 0.0, 0.0};  // 0.5 m off across the tunnel
  constexpr double kPriorSigmaM = 1.0;
  double worst_along = 0.0, min_spread = 1e9;
  LocaliserEstimate last;
  for (int i = 0; i < 2 * kPingsPerScan; ++i) {
    const Ping p = ping(tunnel, truth, placed, i, kPriorSigmaM, 2.0);
    last = f.localiser.on_ray(p.ray, p.state);
    worst_along = std::max(worst_along, std::abs(last.corrected.position.y - truth.position.y));
    if (i > kPingsPerScan) min_spread = std::min(min_spread, last.spread_horizontal_m);
  }
  EXPECT_LT(std::abs(last.corrected.position.x - truth.position.x), 0.25);
  // Along the tunnel the mean wanders as the particles are resampled for what they say across
  // it, but within the prior's 2σ: it never runs away (measured up to 1.52σ).
  EXPECT_LT(worst_along, 2.0 * kPriorSigmaM) << "the along-tunnel correction diverged";
  // The spread stays the along-tunnel prior's (the cross-tunnel part has collapsed): the
  // filter does not pretend to know where along the tunnel it is.
  EXPECT_GT(min_spread, 0.5 * kPriorSigmaM);
  EXPECT_LT(last.spread_horizontal_m, 2.0 * kPriorSigmaM);
}

// Open water: no wall in range, nothing to weigh. The correction stays at zero and the
// particles are never resampled.
TEST(Localiser, OpenWaterLeavesThePriorAlone) {
  Walls none;
  none.closed = false;
  none.pillar = false;
  none.x_min = -100.0;
  none.x_max = 100.0;
  OctreeMap map = survey_map(none, {{{0.0, 0.0, -2.0}, 0.0, 0.0, 0.0}}, 1);
  Filter f(filter_config(20));
  f.localiser.start_from(map.snapshot());
  const BodyPose at{{0.0, 0.0, -2.0}, 0.0, 0.0, 0.0};
  LocaliserEstimate last;
  for (int i = 0; i < kPingsPerScan / 2; ++i) {
    const Ping p = ping(none, at, at, i, 1.0, 3.0);
    last = f.localiser.on_ray(p.ray, p.state);
  }
  EXPECT_EQ(f.localiser.stats().weighed, 0U);
  EXPECT_EQ(f.localiser.stats().resamplings, 0U);
  EXPECT_LT(std::hypot(last.offset.shift.x, last.offset.shift.y), 0.4);
  EXPECT_GT(last.spread_horizontal_m, 0.7);
}

// The first dive in a place: no map to localise against, so the first scans make the frame and
// the correction starts at zero.
TEST(Localiser, AnEmptyMapStartsAtZeroAndBuildsTheParticlesMaps) {
  const Walls room;
  Filter f(filter_config(20));
  const BodyPose at{{0.0, 0.0, -2.0}, 0.0, 0.0, 0.0};
  PlacedRay corrected;
  const Ping p0 = ping(room, at, at, 0, 1.0, 3.0);
  const LocaliserEstimate e = f.localiser.on_ray(p0.ray, p0.state, &corrected);
  EXPECT_EQ(e.offset, PoseOffset{});
  EXPECT_EQ(corrected.origin.x, p0.ray.origin.x);
  ASSERT_TRUE(corrected.reading.has_value());
  for (int i = 1; i < kPingsPerScan; ++i) {
    const Ping p = ping(room, at, at, i, 1.0, 3.0);
    (void)f.localiser.on_ray(p.ray, p.state);
  }
  ASSERT_NE(f.localiser.best(), nullptr);
  EXPECT_FALSE(f.localiser.best()->map.empty());
  EXPECT_GT(f.localiser.stats().cell_updates, 0U);
}

std::vector<LocaliserEstimate> run_room(std::uint64_t seed) {
  const Walls room;
  OctreeMap map = survey_map(room, {kRoomStations.front()}, 1);
  Filter f(filter_config(30, seed));
  f.localiser.start_from(map.snapshot());
  const BodyPose truth{{1.0, 1.0, -2.0}, 20.0, 0.0, 0.0};
  const BodyPose placed{{1.4, 0.8, -2.0}, 22.0, 0.0, 0.0};
  std::vector<LocaliserEstimate> out;
  for (int i = 0; i < kPingsPerScan; ++i) {
    const Ping p = ping(room, truth, placed, i, 1.0, 3.0);
    out.push_back(f.localiser.on_ray(p.ray, p.state));
  }
  return out;
}

TEST(Localiser, IsDeterministicForASeed) {
  const auto a = run_room(11), b = run_room(11), c = run_room(12);
  ASSERT_EQ(a.size(), b.size());
  bool differs = false;
  for (std::size_t i = 0; i < a.size(); ++i) {
    EXPECT_EQ(a[i].offset, b[i].offset) << "ping " << i;
    EXPECT_EQ(a[i].effective_particles, b[i].effective_particles) << "ping " << i;
    differs = differs || !(a[i].offset == c[i].offset);
  }
  EXPECT_TRUE(differs) << "another seed gave the same run";
}

// Degrading: fewer particles keep the estimate; none switches the filter to its prior.
TEST(Localiser, DegradesToFewerParticlesThenOff) {
  const Walls room;
  OctreeMap map = survey_map(room, {kRoomStations.front()}, 1);
  Filter f(filter_config(40));
  f.localiser.start_from(map.snapshot());
  const BodyPose at{{0.5, 0.5, -2.0}, 10.0, 0.0, 0.0};
  LocaliserEstimate e;
  for (int i = 0; i < kPingsPerScan / 2; ++i) {
    const Ping p = ping(room, at, at, i, 0.5, 2.0);
    e = f.localiser.on_ray(p.ray, p.state);
  }
  f.localiser.set_particle_count(10);
  EXPECT_EQ(f.localiser.particle_count(), 10U);
  const Ping p = ping(room, at, at, kPingsPerScan / 2, 0.5, 2.0);
  e = f.localiser.on_ray(p.ray, p.state);
  EXPECT_EQ(e.particles, 10U);
  f.localiser.set_particle_count(0);
  EXPECT_EQ(f.localiser.best(), nullptr);
  const Ping q = ping(room, at, at, kPingsPerScan / 2 + 1, 0.5, 2.0);
  PlacedRay corrected;
  e = f.localiser.on_ray(q.ray, q.state, &corrected);
  EXPECT_EQ(e.particles, 0U);
  EXPECT_TRUE(std::isfinite(corrected.origin.x));
  // Off stays off.
  f.localiser.set_particle_count(10);
  EXPECT_EQ(f.localiser.particle_count(), 0U);
}

// A ping without a return is evidence of water only as far as the map's sensor model says (the
// fan model carves free_without_return_m of it): a wall the map holds beyond that range must not
// count against the pose. With the whole ping as evidence (the slice model's rule) it does.
TEST(PingLikelihood, APingWithoutAReturnWeighsOnlyAsFarAsTheMapCarves) {
  const Walls room;
  const OctreeMap map = survey_map(room, {kRoomStations.front()}, 1);
  const MapConfig config = scene_map_config();
  const BodyPose at{{0.0, 0.0, -2.0}, 0.0, 0.0, 0.0};  // the north wall 7 m ahead
  Ping p = ping(room, at, at, 0, 0.0, 0.0);
  p.ray.intensities.assign(kBins, 8);  // no return
  const auto ll = [&](const BeamModelParams& beam) {
    PingLikelihoodParams params;
    follow_sensor_model(params, beam);
    PingLikelihood likelihood(params, map.scale(), map.resolution());
    const PingMeasurement m = likelihood.read(p.ray);
    EXPECT_TRUE(m.usable);
    EXPECT_FALSE(m.return_m.has_value());
    return likelihood.log_likelihood(m, p.ray, map);
  };
  ASSERT_LT(config.beam.fan.free_without_return_m, 7.0);
  EXPECT_EQ(ll(config.beam), 0.0);
  BeamModelParams slice = config.beam;
  slice.shape = BeamShape::slice;
  EXPECT_LT(ll(slice), 0.0);
}

// The likelihood reads a return's wall where the map's fan model puts it (the centre of power,
// moved by arc_offset_m), so a pose that agrees with the map is not scored a few centimetres off.
TEST(PingLikelihood, ReadsTheReturnWhereTheFanModelPutsTheWall) {
  const Walls room;
  const BodyPose at{{0.0, 0.0, -2.0}, 0.0, 0.0, 0.0};
  const Ping p = ping(room, at, at, 0, 0.0, 0.0);
  const auto read_at = [&](const BeamModelParams& beam) {
    PingLikelihoodParams params;
    follow_sensor_model(params, beam);
    PingLikelihood likelihood(params, LogOddsScale{}, 0.1);
    const PingMeasurement m = likelihood.read(p.ray);
    EXPECT_TRUE(m.return_m.has_value());
    return m.return_m.value_or(0.0);
  };
  BeamModelParams fan = scene_map_config().beam;
  ASSERT_EQ(fan.shape, BeamShape::fan);
  fan.fan.arc_offset_m = 0.0;
  const double centre = read_at(fan);
  fan.fan.arc_offset_m = -0.05;
  EXPECT_NEAR(read_at(fan), centre - 0.05, 1e-9);
  BeamModelParams slice = fan;
  slice.shape = BeamShape::slice;
  EXPECT_NEAR(read_at(slice), centre, 1e-9) << "the slice model has no offset";
}

// A ping joins the particles' maps map_delay_pings pings after it weighed them; flush() adds
// what is still waiting.
TEST(Localiser, DelaysEachPingIntoTheParticlesMaps) {
  const Walls room;
  LocaliseConfig c = filter_config(5);
  c.map_delay_pings = 4;
  Filter f(c);
  const BodyPose at{{0.0, 0.0, -2.0}, 0.0, 0.0, 0.0};
  for (int i = 0; i < 4; ++i) {
    const Ping p = ping(room, at, at, i, 1.0, 3.0);
    (void)f.localiser.on_ray(p.ray, p.state);
  }
  EXPECT_EQ(f.localiser.stats().cell_updates, 0U);
  EXPECT_TRUE(f.localiser.best()->map.empty());
  const Ping p = ping(room, at, at, 4, 1.0, 3.0);
  (void)f.localiser.on_ray(p.ray, p.state);
  const std::uint64_t one_ping = f.localiser.stats().cell_updates;
  EXPECT_GT(one_ping, 0U);
  EXPECT_EQ(f.localiser.best()->pending.size(), 4U);
  f.localiser.flush();
  EXPECT_GT(f.localiser.stats().cell_updates, one_ping);
  EXPECT_EQ(f.localiser.best()->pending.size(), 0U);
}

// Resampling waits for resample_min_pings weighed pings, whatever the effective count says.
TEST(Localiser, ResamplesNoMoreOftenThanConfigured) {
  const Walls room;
  OctreeMap map = survey_map(room, {kRoomStations.front()}, 1);
  LocaliseConfig c = filter_config(20);
  c.resample_min_pings = 60;
  c.resample_threshold = 1.0;  // the effective count alone would resample after every ping
  Filter f(c);
  f.localiser.start_from(map.snapshot());
  const BodyPose truth{{1.0, 1.0, -2.0}, 20.0, 0.0, 0.0};
  const BodyPose placed{{1.4, 0.8, -2.0}, 22.0, 0.0, 0.0};
  for (int i = 0; i < kPingsPerScan; ++i) {
    const Ping p = ping(room, truth, placed, i, 1.0, 3.0);
    (void)f.localiser.on_ray(p.ray, p.state);
  }
  const LocaliserStats& st = f.localiser.stats();
  ASSERT_GE(st.weighed, 120U);
  EXPECT_GE(st.resamplings, 1U);
  EXPECT_LE(st.resamplings, st.weighed / 60);
}

TEST(PoseOffset, TurnsTheHeadAboutTheVehicle) {
  pose::RovState s;
  s.position = {10.0, 20.0, -3.0};
  s.heading_deg = 350.0;
  PlacedRay ray;
  ray.origin = {10.0, 21.0, -3.0};  // 1 m north of the reference point
  ray.direction = {0.0, 1.0, 0.0};
  ray.plane_normal = {0.0, 0.0, -1.0};
  ray.intensities = {1, 2, 3};
  const PlacedRay out = corrected_ray(ray, s, {{0.5, 0.0, 0.1}, 90.0});
  // Turning 90° clockwise takes north to east.
  EXPECT_NEAR(out.origin.x, 11.5, 1e-9);
  EXPECT_NEAR(out.origin.y, 20.0, 1e-9);
  EXPECT_NEAR(out.origin.z, -2.9, 1e-9);
  EXPECT_NEAR(out.direction.x, 1.0, 1e-9);
  EXPECT_EQ(out.intensities, ray.intensities);
  EXPECT_NEAR(corrected_state(s, {{}, 20.0}).heading_deg, 10.0, 1e-9);
}

// ---- Scan matching (method scan_match): a completed scan matched against the map -----------

LocaliseConfig scan_config() {
  LocaliseConfig c = filter_config(1);
  c.method = LocaliseMethod::scan_match;
  c.scan_match.correction_smoothing_s = 0.0;  // the match's correction at once: easier to read
  return c;
}

// Runs `scans` full turns at `truth`, placed at `placed` (a turn is complete when the head is
// back where it began: 201 pings), and one ping more, placed with the last match's correction.
struct ScanRun {
  LocaliserEstimate last;
  std::optional<ScanMatchResult> match;  // the last completed scan's
};
ScanRun run_scans(Filter& f, const Walls& walls, const BodyPose& truth, const BodyPose& placed,
                  int scans, double sigma_h_m, double sigma_heading_deg, int first_index = 0) {
  ScanRun run;
  for (int i = 0; i < scans * (kPingsPerScan + 1) + 1; ++i) {
    const Ping p = ping(walls, truth, placed, first_index + i, sigma_h_m, sigma_heading_deg);
    run.last = f.localiser.on_ray(p.ray, p.state);
    if (run.last.scan_completed) run.match = run.last.scan_match;
  }
  return run;
}

// The ROV landed in a mapped room, its estimated pose 1 m and 5° off: one scan's match puts it
// back within 0.1 m and 1°.
TEST(ScanMatch, RecoversAKnownOffsetInARoom) {
  const Walls room;
  OctreeMap map = survey_map(room, kRoomStations, 2);
  Filter f(scan_config());
  f.localiser.start_from(map.snapshot());
  const BodyPose truth{{1.0, 1.0, -2.0}, 20.0, 0.0, 0.0};
  const BodyPose placed{{1.0 + 0.6, 1.0 - 0.8, -2.0}, 25.0, 0.0, 0.0};  // 1 m and 5° off
  const LocaliserEstimate last = run_scans(f, room, truth, placed, 1, 1.0, 5.0).last;
  EXPECT_EQ(f.localiser.stats().scans_matched, 1U);
  EXPECT_LT(std::hypot(last.corrected.position.x - truth.position.x,
                       last.corrected.position.y - truth.position.y),
            0.1)
      << "offset " << last.offset.shift.x << ", " << last.offset.shift.y;
  EXPECT_LT(heading_error(last.corrected.heading_deg, truth.heading_deg), 1.0);
  // The match is sharp in every direction, and says so.
  EXPECT_LT(last.spread_horizontal_m, 0.2);
  ASSERT_NE(f.localiser.best(), nullptr);
}

// A straight featureless tunnel fixes the ROV across, not along: the across-tunnel error is
// corrected, the along-tunnel offset is left untouched (and its spread stays the prior's).
TEST(ScanMatch, LeavesTheAlongTunnelOffsetUntouched) {
  const Walls tunnel = featureless_tunnel();
  std::vector<BodyPose> stations;
  for (double y = -12.0; y <= 16.0; y += 4.0) stations.push_back({{0.0, y, -2.0}, 0.0, 0.0, 0.0});
  OctreeMap map = survey_map(tunnel, stations, 1);
  Filter f(scan_config());
  f.localiser.start_from(map.snapshot());
  const BodyPose truth{{0.0, 2.0, -2.0}, 0.0, 0.0, 0.0};
  const BodyPose placed{{0.5, 2.8, -2.0}, 0.0, 0.0, 0.0};  // 0.5 m across, 0.8 m along
  const ScanRun run = run_scans(f, tunnel, truth, placed, 1, 1.0, 0.5);
  const LocaliserEstimate& last = run.last;
  EXPECT_EQ(f.localiser.stats().scans_matched, 1U);
  EXPECT_EQ(f.localiser.stats().scans_one_direction, 1U);
  EXPECT_LT(std::abs(last.corrected.position.x - truth.position.x), 0.1);
  EXPECT_LT(std::abs(last.offset.shift.y), 0.02) << "the along-tunnel offset moved";
  EXPECT_GT(last.spread_horizontal_m, 0.5);
  ASSERT_TRUE(run.match.has_value());
  EXPECT_GT(std::abs(run.match->flat_axis.y), 0.99) << "the flat axis is the tunnel's";
}

// A scan that sees almost nothing (a thin post in open water) is not matched: nothing changes.
TEST(ScanMatch, AScanWithTooFewReturnsChangesNothing) {
  Walls post;
  post.closed = false;
  post.x_min = -100.0;
  post.x_max = 100.0;
  post.px = 3.0;
  post.py = 0.0;
  post.half = 0.2;
  OctreeMap map = survey_map(post, {{{0.0, 0.0, -2.0}, 0.0, 0.0, 0.0}}, 1);
  Filter f(scan_config());
  f.localiser.start_from(map.snapshot());
  const BodyPose truth{{0.0, 0.0, -2.0}, 0.0, 0.0, 0.0};
  const BodyPose placed{{0.3, 0.2, -2.0}, 0.0, 0.0, 0.0};
  const ScanRun run = run_scans(f, post, truth, placed, 1, 1.0, 0.5);
  const LocaliserEstimate& last = run.last;
  EXPECT_EQ(f.localiser.stats().scans, 1U);
  EXPECT_EQ(f.localiser.stats().scans_matched, 0U);
  ASSERT_TRUE(run.match.has_value());
  EXPECT_EQ(run.match->status, ScanMatchStatus::too_few_points);
  EXPECT_EQ(last.offset, PoseOffset{});
}

// A first dive: a room mapped from one station, then the estimate drifts 0.8 m off while the
// ROV moves to a second station (a drift that persists). Matched against the first scans the
// corrected pose ends within 0.3 m; without matching it stays 0.8 m off.
double drifted_room_error(MatchScans match) {
  const Walls room;
  LocaliseConfig c = scan_config();
  c.match = match;
  c.horizontal_tau_s = 3600.0;
  c.scan_match.correction_smoothing_s = 2.0;
  Filter f(c);
  const BodyPose a = kRoomStations[0];
  int index = 0;
  (void)run_scans(f, room, a, a, 2, 0.2, 0.5, index);
  index += 2 * (kPingsPerScan + 1) + 1;
  const BodyPose b{{-2.0, 3.0, -2.0}, 40.0, 0.0, 0.0};
  // The transit: the head keeps turning while the error grows to 0.8 m.
  constexpr int kTransit = 100;
  for (int i = 0; i < kTransit; ++i) {
    const double k = static_cast<double>(i + 1) / kTransit;
    const BodyPose truth{a.position + (b.position - a.position) * k,
                         a.heading_deg + (b.heading_deg - a.heading_deg) * k, 0.0, 0.0};
    BodyPose placed = truth;
    placed.position = placed.position + Vec3{0.48, -0.64, 0.0} * k;
    const Ping p = ping(room, truth, placed, index++, 0.2 + 0.8 * k, 0.5);
    (void)f.localiser.on_ray(p.ray, p.state);
  }
  BodyPose placed_b = b;
  placed_b.position = placed_b.position + Vec3{0.48, -0.64, 0.0};
  const LocaliserEstimate last = run_scans(f, room, b, placed_b, 2, 1.0, 0.5, index).last;
  return std::hypot(last.corrected.position.x - b.position.x,
                    last.corrected.position.y - b.position.y);
}

TEST(ScanMatch, PullsADriftedEstimateBackOntoTheFirstScans) {
  EXPECT_LT(drifted_room_error(MatchScans::all), 0.3);
  EXPECT_GT(drifted_room_error(MatchScans::none), 0.7);
}

TEST(ScanMatch, IsDeterministic) {
  const auto run = [] {
    const Walls room;
    OctreeMap map = survey_map(room, kRoomStations, 1);
    Filter f(scan_config());
    f.localiser.start_from(map.snapshot());
    const BodyPose truth{{1.0, 1.0, -2.0}, 20.0, 0.0, 0.0};
    const BodyPose placed{{1.4, 0.8, -2.0}, 22.0, 0.0, 0.0};
    return run_scans(f, room, truth, placed, 1, 1.0, 3.0).last.offset;
  };
  EXPECT_EQ(run(), run());
}

// The matcher on its own: points on the room's walls, a prior of no spread (a first scan with
// floors of 0), a window bounded by min_search_m: a finite result, no correction to make.
TEST(ScanMatch, APriorOfNoSpreadGivesAFiniteMatch) {
  const Walls room;
  OctreeMap map = survey_map(room, kRoomStations, 1);
  const Vec3 at{0.0, 0.0, -2.0};
  std::vector<Vec3> points;
  for (int i = 0; i < 180; ++i) {
    const double a = i * 2.0 * std::numbers::pi / 180.0;
    const Vec3 d{std::cos(a), std::sin(a), 0.0};
    const double r = room.range(at, d);
    if (std::isfinite(r) && r < 11.0) points.push_back(at + d * r);
  }
  ASSERT_GT(points.size(), 100U);
  const ScanMatchResult r =
      match_scan(points, at, ScanMatchPrior{0.0, 0.0, 0.0, 0.0}, map.snapshot(), {});
  EXPECT_TRUE(std::isfinite(r.dx) && std::isfinite(r.dy) && std::isfinite(r.cov_xx));
  EXPECT_LT(std::hypot(r.dx, r.dy), 0.1);
  EXPECT_GT(r.overlap, 0.5);
}

// ---- The scan graph (method scan_graph): a whole dive's scans placed against each other -------

struct GraphDive {
  std::vector<PlacedRay> rays;
  std::vector<pose::RovState> states;
  std::vector<BodyPose> truth;
};

// Appends `scans` full turns at `truth`, placed at `truth` shifted by `error`, `delay_ns` later
// than the pings' own schedule.
void add_scans(GraphDive& dive, const Walls& walls, const BodyPose& truth, Vec3 error, int scans,
               double sigma_h_m, std::int64_t delay_ns = 0) {
  BodyPose placed = truth;
  placed.position = placed.position + error;
  for (int i = 0; i < scans * (kPingsPerScan + 1); ++i) {
    Ping p = ping(walls, truth, placed, static_cast<int>(dive.rays.size()), sigma_h_m, 0.5);
    p.ray.time_ns += delay_ns;
    p.state.t_ns += delay_ns;
    dive.rays.push_back(p.ray);
    dive.states.push_back(p.state);
    dive.truth.push_back(truth);
  }
}

LocaliseConfig graph_config() {
  LocaliseConfig c = filter_config(1);
  c.method = LocaliseMethod::scan_graph;
  c.horizontal_tau_s = 3600.0;
  return c;
}

// The horizontal error of each ping, corrected by `offsets`, against its truth.
Vec3 corrected_error(const GraphDive& dive, const std::vector<PoseOffset>& offsets, std::size_t i) {
  const Vec3 e = dive.states[i].position + offsets[i].shift - dive.truth[i].position;
  return {e.x, e.y, 0.0};
}

// A first dive: two scans from one station placed well (sigma 0.2 m), then two from another
// whose estimate has drifted 0.8 m (sigma 1 m). The graph puts the second station's scans back
// onto the first's walls; without the pairs (the prior alone) they stay 0.8 m off.
TEST(ScanGraph, PlacesADriftedStationOntoTheFirst) {
  const Walls room;
  const Vec3 drift{0.48, -0.64, 0.0};
  GraphDive dive;
  add_scans(dive, room, kRoomStations[0], {}, 2, 0.2);
  const std::size_t second = dive.rays.size();
  add_scans(dive, room, {{-2.0, 3.0, -2.0}, 40.0, 0.0, 0.0}, drift, 2, 1.0);
  const MapParams params = scene_map_config().map_params();
  ScanGraphReport report;
  const auto offsets = solve_scan_graph(dive.rays, dive.states, graph_config(), params, &report);
  ASSERT_EQ(offsets.size(), dive.rays.size());
  EXPECT_EQ(report.scans, 4U);
  EXPECT_GE(report.pairs_matched, 4U);
  EXPECT_EQ(report.pairs_down_weighted, 0U);
  for (const std::size_t i : {second, dive.rays.size() - 1}) {
    EXPECT_LT(norm(corrected_error(dive, offsets, i)), 0.15) << "ping " << i;
  }
  EXPECT_LT(norm(corrected_error(dive, offsets, 0)), 0.15);

  LocaliseConfig prior_only = graph_config();
  prior_only.scan_graph.max_pairs_per_scan = 0;
  const auto unmatched = solve_scan_graph(dive.rays, dive.states, prior_only, params);
  EXPECT_GT(norm(corrected_error(dive, unmatched, dive.rays.size() - 1)), 0.7);

  // Solved in blocks of two scans, the stations are separate graphs: no pair joins them.
  LocaliseConfig blocks = graph_config();
  blocks.scan_graph.max_scans = 2;
  ScanGraphReport block_report;
  const auto apart = solve_scan_graph(dive.rays, dive.states, blocks, params, &block_report);
  EXPECT_EQ(block_report.blocks, 2U);
  EXPECT_GT(norm(corrected_error(dive, apart, dive.rays.size() - 1)), 0.7);
}

// The pings of a transit between two stations belong to no scan (a pause in the pings before
// and after it breaks the scans it would join): they take the corrections of the scans on
// either side, interpolated in time.
TEST(ScanGraph, InterpolatesTheTransitBetweenTwoScans) {
  const Walls room;
  const Vec3 drift{0.48, -0.64, 0.0};
  const BodyPose a = kRoomStations[0];
  const BodyPose b{{-2.0, 3.0, -2.0}, 40.0, 0.0, 0.0};
  GraphDive dive;
  add_scans(dive, room, a, {}, 2, 0.2);
  const std::size_t transit = dive.rays.size();
  constexpr int kTransit = 60;                    // less than a turn: no scan completes
  constexpr std::int64_t kPause = 6'000'000'000;  // more than scan_match.max_gap_s
  for (int i = 0; i < kTransit; ++i) {
    const double k = static_cast<double>(i + 1) / kTransit;
    const BodyPose truth{a.position + (b.position - a.position) * k,
                         a.heading_deg + (b.heading_deg - a.heading_deg) * k, 0.0, 0.0};
    BodyPose placed = truth;
    placed.position = placed.position + drift * k;
    Ping p = ping(room, truth, placed, static_cast<int>(dive.rays.size()), 0.2 + 0.8 * k, 0.5);
    p.ray.time_ns += kPause;
    p.state.t_ns += kPause;
    dive.rays.push_back(p.ray);
    dive.states.push_back(p.state);
    dive.truth.push_back(truth);
  }
  add_scans(dive, room, b, drift, 2, 1.0, 2 * kPause);
  ScanGraphReport report;
  const auto offsets = solve_scan_graph(dive.rays, dive.states, graph_config(),
                                        scene_map_config().map_params(), &report);
  ASSERT_EQ(report.nodes.size(), 4U);
  const Vec3 before = report.nodes[1].correction, after = report.nodes[2].correction;
  ASSERT_GT(norm(after - before), 0.5);
  // Each transit ping's correction lies on the way from the one scan's to the other's, and
  // further along it the later it is.
  double last_f = -1.0;
  for (int i = 0; i < kTransit; i += 10) {
    const Vec3 c = offsets[transit + static_cast<std::size_t>(i)].shift;
    const double f = dot(c - before, after - before) / dot(after - before, after - before);
    EXPECT_GE(f, 0.0);
    EXPECT_LE(f, 1.0);
    EXPECT_GT(f, last_f);
    EXPECT_LT(norm(c - (before + (after - before) * f)), 1e-9);
    last_f = f;
  }
}

// Along a featureless tunnel the pairs fix the stations across it, never along: the second
// station's across error is taken out, its along error is left (the prior's zero).
TEST(ScanGraph, CorrectsAcrossAFeaturelessTunnelOnly) {
  const Walls tunnel = featureless_tunnel();
  GraphDive dive;
  add_scans(dive, tunnel, {{0.0, 0.0, -2.0}, 0.0, 0.0, 0.0}, {}, 2, 0.2);
  add_scans(dive, tunnel, {{0.0, 2.0, -2.0}, 0.0, 0.0, 0.0}, {0.5, 0.8, 0.0}, 2, 1.0);
  ScanGraphReport report;
  const auto offsets = solve_scan_graph(dive.rays, dive.states, graph_config(),
                                        scene_map_config().map_params(), &report);
  EXPECT_GT(report.pairs_one_direction, 0U);
  const std::size_t last = dive.rays.size() - 1;
  EXPECT_LT(std::abs(corrected_error(dive, offsets, last).x), 0.1);
  EXPECT_LT(std::abs(offsets[last].shift.y), 0.05) << "the along-tunnel offset moved";
}

// Only the scan planes asked for become nodes; with none, every correction is zero.
TEST(ScanGraph, WithoutNodesChangesNothingAndIsDeterministic) {
  const Walls room;
  GraphDive dive;
  add_scans(dive, room, kRoomStations[0], {}, 1, 0.2);
  add_scans(dive, room, {{-2.0, 3.0, -2.0}, 40.0, 0.0, 0.0}, {0.3, 0.2, 0.0}, 1, 1.0);
  const MapParams params = scene_map_config().map_params();
  LocaliseConfig none = graph_config();
  none.scan_graph.planes = MatchScans::vertical;  // the scene's scans are horizontal
  ScanGraphReport report;
  const auto unchanged = solve_scan_graph(dive.rays, dive.states, none, params, &report);
  EXPECT_EQ(report.scans, 0U);
  for (const PoseOffset& o : unchanged) EXPECT_EQ(o, PoseOffset{});
  EXPECT_EQ(solve_scan_graph(dive.rays, dive.states, graph_config(), params),
            solve_scan_graph(dive.rays, dive.states, graph_config(), params));
  // A state that is not finite costs its scan its node, and every correction stays finite.
  GraphDive broken = dive;
  broken.states[10].position.x = std::numeric_limits<double>::quiet_NaN();
  ScanGraphReport broken_report;
  for (const PoseOffset& o :
       solve_scan_graph(broken.rays, broken.states, graph_config(), params, &broken_report)) {
    EXPECT_TRUE(std::isfinite(o.shift.x) && std::isfinite(o.shift.y));
  }
  EXPECT_EQ(broken_report.scans, 1U);
  // Mismatched inputs: no correction, not a crash.
  dive.states.pop_back();
  for (const PoseOffset& o : solve_scan_graph(dive.rays, dive.states, graph_config(), params)) {
    EXPECT_EQ(o, PoseOffset{});
  }
}

// The filter's interface refuses it: the graph needs the whole dive.
TEST(ScanGraph, IsNotAPingByPingMethod) {
  EXPECT_THROW(Filter f(graph_config()), std::invalid_argument);
}

// ---- The Kalman filter (method kalman): the position corrected ping by ping -------------------

LocaliseConfig kalman_filter_config() {
  LocaliseConfig c = filter_config(1);
  c.method = LocaliseMethod::kalman;
  return c;
}

double horizontal_error(const LocaliserEstimate& e, const BodyPose& truth) {
  return std::hypot(e.corrected.position.x - truth.position.x,
                    e.corrected.position.y - truth.position.y);
}

// The ROV landed in a mapped room, its estimated position 1 m off: the returns' ranges against
// the map pull it back within a scan.
TEST(KalmanLocaliser, PullsAnOffsetPositionBackOntoTheMap) {
  const Walls room;
  OctreeMap map = survey_map(room, kRoomStations, 2);
  Filter f(kalman_filter_config());
  f.localiser.start_from(map.snapshot());
  const BodyPose truth{{1.0, 1.0, -2.0}, 20.0, 0.0, 0.0};
  const BodyPose placed{{1.0 + 0.6, 1.0 - 0.8, -2.0}, 20.0, 0.0, 0.0};  // 1 m off
  LocaliserEstimate last;
  double worst_second_scan = 0.0;
  for (int i = 0; i < 2 * kPingsPerScan; ++i) {
    const Ping p = ping(room, truth, placed, i, 1.0, 0.5);
    last = f.localiser.on_ray(p.ray, p.state);
    if (i >= kPingsPerScan)
      worst_second_scan = std::max(worst_second_scan, horizontal_error(last, truth));
  }
  EXPECT_LT(horizontal_error(last, truth), 0.15)
      << "offset " << last.offset.shift.x << ", " << last.offset.shift.y;
  EXPECT_LT(worst_second_scan, 0.3);
  EXPECT_LT(last.spread_horizontal_m, 0.3) << "the filter knows it has been corrected";
  EXPECT_EQ(last.offset.heading_deg, 0.0) << "the heading is the compass's";
  EXPECT_EQ(last.offset.shift.z, 0.0) << "the depth is the gauge's";
  EXPECT_GT(f.localiser.stats().weighed, 50U);
}

// A perfect estimate stays perfect: the map's pull must not move a pose that agrees with it.
TEST(KalmanLocaliser, HoldsAPerfectPose) {
  const Walls room;
  OctreeMap map = survey_map(room, kRoomStations, 2);
  Filter f(kalman_filter_config());
  f.localiser.start_from(map.snapshot());
  const BodyPose truth{{1.0, 1.0, -2.0}, 20.0, 0.0, 0.0};
  double worst = 0.0;
  for (int i = 0; i < 2 * kPingsPerScan; ++i) {
    const Ping p = ping(room, truth, truth, i, 1.0, 0.5);
    worst = std::max(worst, horizontal_error(f.localiser.on_ray(p.ray, p.state), truth));
  }
  EXPECT_LT(worst, 0.1);
}

// A straight featureless tunnel: the side walls fix the ROV across it; along it every range is
// the same wherever the ROV is, so the along-tunnel offset stays at its prior.
TEST(KalmanLocaliser, CorrectsAcrossAFeaturelessTunnelOnly) {
  const Walls tunnel = featureless_tunnel();
  std::vector<BodyPose> stations;
  for (double y = -12.0; y <= 16.0; y += 4.0) stations.push_back({{0.0, y, -2.0}, 0.0, 0.0, 0.0});
  OctreeMap map = survey_map(tunnel, stations, 1);
  Filter f(kalman_filter_config());
  f.localiser.start_from(map.snapshot());
  const BodyPose truth{{0.0, 2.0, -2.0}, 0.0, 0.0, 0.0};
  const BodyPose placed{{0.5, 2.8, -2.0}, 0.0, 0.0, 0.0};  // 0.5 m across, 0.8 m along
  LocaliserEstimate last;
  for (int i = 0; i < 2 * kPingsPerScan; ++i) {
    const Ping p = ping(tunnel, truth, placed, i, 1.0, 0.5);
    last = f.localiser.on_ray(p.ray, p.state);
  }
  EXPECT_LT(std::abs(last.corrected.position.x - truth.position.x), 0.15);
  EXPECT_LT(std::abs(last.offset.shift.y), 0.1) << "the along-tunnel offset moved";
  EXPECT_GT(last.spread_horizontal_m, 0.5) << "along the tunnel the prior's spread remains";
}

// Open water: nothing to check a range against; the offset stays at zero, its spread the prior's.
TEST(KalmanLocaliser, OpenWaterLeavesThePriorAlone) {
  Walls none;
  none.closed = false;
  none.pillar = false;
  none.x_min = -100.0;
  none.x_max = 100.0;
  OctreeMap map = survey_map(none, {{{0.0, 0.0, -2.0}, 0.0, 0.0, 0.0}}, 1);
  Filter f(kalman_filter_config());
  f.localiser.start_from(map.snapshot());
  const BodyPose at{{0.0, 0.0, -2.0}, 0.0, 0.0, 0.0};
  LocaliserEstimate last;
  for (int i = 0; i < kPingsPerScan / 2; ++i) {
    const Ping p = ping(none, at, at, i, 1.0, 3.0);
    last = f.localiser.on_ray(p.ray, p.state);
  }
  EXPECT_EQ(f.localiser.stats().weighed, 0U);
  EXPECT_EQ(last.offset, PoseOffset{});
  EXPECT_GT(last.spread_horizontal_m, 1.0);
}

// A return far from where the map expects its surface (a ghost, a wall not yet mapped) is
// refused by the gate instead of dragging the position metres away.
TEST(KalmanLocaliser, RefusesAReturnOutsideTheGate) {
  const Walls room;
  OctreeMap map = survey_map(room, kRoomStations, 2);
  LocaliseConfig c = kalman_filter_config();
  Filter f(c);
  f.localiser.start_from(map.snapshot());
  // Placed 2.5 m off with a prior of 0.3 m: the map's walls are where the prior says they
  // cannot be.
  const BodyPose truth{{1.0, 1.0, -2.0}, 20.0, 0.0, 0.0};
  const BodyPose placed{{3.5, 1.0, -2.0}, 20.0, 0.0, 0.0};
  LocaliserEstimate last;
  for (int i = 0; i < kPingsPerScan; ++i) {
    const Ping p = ping(room, truth, placed, i, 0.3, 0.5);
    last = f.localiser.on_ray(p.ray, p.state);
  }
  EXPECT_GT(f.localiser.stats().outside_gate, 10U);
  EXPECT_LT(std::hypot(last.offset.shift.x, last.offset.shift.y), 1.0);
}

TEST(KalmanLocaliser, SwitchedOffRelaxesToZero) {
  const Walls room;
  OctreeMap map = survey_map(room, kRoomStations, 2);
  Filter f(kalman_filter_config());
  f.localiser.start_from(map.snapshot());
  const BodyPose truth{{1.0, 1.0, -2.0}, 20.0, 0.0, 0.0};
  const BodyPose placed{{1.6, 0.2, -2.0}, 20.0, 0.0, 0.0};
  int i = 0;
  LocaliserEstimate last;
  for (; i < kPingsPerScan; ++i) {
    const Ping p = ping(room, truth, placed, i, 1.0, 0.5);
    last = f.localiser.on_ray(p.ray, p.state);
  }
  const double corrected = std::hypot(last.offset.shift.x, last.offset.shift.y);
  EXPECT_GT(corrected, 0.5);
  f.localiser.set_particle_count(0);
  EXPECT_EQ(f.localiser.particle_count(), 0U);
  EXPECT_EQ(f.localiser.best(), nullptr);
  // Two minutes later (two correlation times of the default 60 s) the offset has relaxed.
  Ping p = ping(room, truth, placed, i, 1.0, 0.5);
  p.state.t_ns += 120'000'000'000;
  last = f.localiser.on_ray(p.ray, p.state);
  EXPECT_LT(std::hypot(last.offset.shift.x, last.offset.shift.y), 0.2 * corrected);
  EXPECT_FALSE(last.weighed);
}

TEST(LocaliseConfig, DefaultsAndErrorsNameTheKey) {
  nlohmann::json empty = nlohmann::json::object();
  protocol::ConfigNode node(empty, "localise");
  EXPECT_EQ(parse_localise_config(node), LocaliseConfig{});

  const auto error = [](nlohmann::json j) -> std::string {
    try {
      protocol::ConfigNode n(j, "localise");
      (void)parse_localise_config(n);
    } catch (const protocol::ConfigError& e) {
      return e.what();
    }
    return "";
  };
  EXPECT_NE(error({{"particles", 0}}).find("localise.particles"), std::string::npos);
  EXPECT_NE(error({{"match", "sideways"}}).find("localise.match"), std::string::npos);
  EXPECT_NE(error({{"likelihood", {{"free_p", 0.7}}}}).find("localise.likelihood.free_p"),
            std::string::npos);
  EXPECT_NE(error({{"typo", 1}}).find("typo"), std::string::npos);
  EXPECT_NE(error({{"method", "guess"}}).find("localise.method"), std::string::npos);
  EXPECT_NE(error({{"scan_match", {{"min_points", 0}}}}).find("localise.scan_match.min_points"),
            std::string::npos);
  EXPECT_NE(error({{"kalman", {{"gate_sigmas", 0}}}}).find("localise.kalman.gate_sigmas"),
            std::string::npos);
  nlohmann::json kalman = {{"method", "kalman"}, {"kalman", {{"out_of_plane_rays", 3}}}};
  protocol::ConfigNode k(kalman, "localise");
  const LocaliseConfig parsed = parse_localise_config(k);
  EXPECT_EQ(parsed.method, LocaliseMethod::kalman);
  EXPECT_EQ(parsed.kalman.out_of_plane_rays, 3);
}

}  // namespace
}  // namespace cavemap::mapping::localise
