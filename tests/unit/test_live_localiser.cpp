// The localisation filter on its own thread (daemon/live_localiser.hpp): every ray submitted
// comes back corrected, in order, on the event loop; a filter that cannot keep up halves its
// particles and switches off instead of falling behind; stop() delivers what is still waiting.

#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <memory>
#include <numbers>
#include <thread>
#include <vector>

#include <boost/asio/io_context.hpp>
#include <boost/asio/post.hpp>

#include "cavemap/daemon/live_localiser.hpp"
#include "cavemap/mapping/map_config.hpp"
#include "cavemap/mapping/octree_map.hpp"
#include "cavemap/mapping/sonar_model.hpp"

using namespace cavemap;
using namespace std::chrono_literals;
namespace loc = mapping::localise;

namespace {

constexpr double kBinM = 0.1;
constexpr std::size_t kBins = 120;
constexpr std::int64_t kPingNs = 78'125'000;

// A horizontal head at (0, 0, -2) in a round room of 5 m radius, turning 1.8° a ping.
struct RoomPing {
  mapping::PlacedRay ray;
  mapping::pose::RovState state;
};

RoomPing room_ping(int index) {
  RoomPing p;
  const double a = index * 1.8 * std::numbers::pi / 180.0;
  p.ray.time_ns = 1'700'000'000'000'000'000 + index * kPingNs;
  p.ray.origin = {0.0, 0.0, -2.0};
  p.ray.direction = {std::sin(a), std::cos(a), 0.0};
  p.ray.plane_normal = {0.0, 0.0, 1.0};
  p.ray.bin_length_m = kBinM;
  p.ray.water_surface_z = 0.0;
  p.ray.intensities.assign(kBins, 8);
  for (std::size_t i = 50; i < kBins; ++i) p.ray.intensities[i] = i < 53 ? 200 : 2;
  p.state.t_ns = 5'000'000'000 + index * kPingNs;
  p.state.position = {0.0, 0.0, -2.0};
  p.state.sigma_horizontal_m = 0.3;
  p.state.sigma_vertical_m = 0.1;
  p.state.sigma_heading_deg = 1.0;
  return p;
}

// The filter and its particles' sensor model, and the loop the corrected rays come back on.
struct Live {
  explicit Live(std::uint32_t count, loc::LiveLocaliseConfig limits = {}) {
    map_config.beam.fan.detection.adaptive = false;
    model = std::make_unique<mapping::SonarModel>(map_config.beam, map_config.map_params().scale,
                                                  map_config.resolution_m);
    loc::LocaliseConfig c;
    c.particles = count;
    loc::follow_sensor_model(c.likelihood, map_config.beam);
    auto filter = std::make_unique<loc::Localiser>(
        c,
        [this, m = model.get()](const mapping::PlacedRay& ray, mapping::OctreeMap& map) {
          if (ray.time_ns == hold_at.load()) {
            ++holds;
            while (ray.time_ns == hold_at.load()) std::this_thread::sleep_for(1ms);
          }
          return m->integrate_into(ray, map);
        },
        map_config.map_params());
    live = std::make_unique<daemon::LiveLocaliser>(
        std::move(filter), limits,
        [this](std::function<void()> h) { boost::asio::post(io, std::move(h)); },
        [this](daemon::LocalisedRay&& r) {
          if (std::this_thread::get_id() != loop_thread) wrong_thread = true;
          times.push_back(r.ray.time_ns);
          particles.push_back(r.estimate.particles);
        });
  }
  ~Live() { live->stop(); }

  void submit(int first, int count) {
    for (int i = first; i < first + count; ++i) {
      const RoomPing p = room_ping(i);
      live->submit(p.ray, p.state);
    }
  }
  // Runs the loop until `n` rays came back (or the time is up).
  bool run_until_delivered(std::size_t n, std::chrono::seconds timeout = 60s) {
    const auto end = std::chrono::steady_clock::now() + timeout;
    while (times.size() < n && std::chrono::steady_clock::now() < end) {
      io.run_for(20ms);
      io.restart();
    }
    return times.size() >= n;
  }
  [[nodiscard]] bool in_order() const {
    for (std::size_t i = 1; i < times.size(); ++i) {
      if (times[i] != times[i - 1] + kPingNs) return false;
    }
    return true;
  }

  boost::asio::io_context io;
  mapping::MapConfig map_config;
  std::unique_ptr<mapping::SonarModel> model;
  std::unique_ptr<daemon::LiveLocaliser> live;
  std::thread::id loop_thread = std::this_thread::get_id();
  // The filter's thread waits in the map update of the ray with this time until it changes
  // (a machine stalling it there); `holds` counts the waits begun.
  std::atomic<std::int64_t> hold_at{-1};
  std::atomic<int> holds{0};
  bool wait_for_holds(int n) const {
    const auto end = std::chrono::steady_clock::now() + 60s;
    while (holds.load() < n && std::chrono::steady_clock::now() < end) {
      std::this_thread::sleep_for(1ms);
    }
    return holds.load() >= n;
  }
  bool wrong_thread = false;
  std::vector<std::int64_t> times;
  std::vector<std::size_t> particles;
};

}  // namespace

TEST(LiveLocaliser, EveryRayComesBackCorrectedInOrderOnTheLoop) {
  loc::LiveLocaliseConfig limits;
  limits.max_lag_s = 600.0;  // never degraded here
  Live f(5, limits);
  f.live->start();
  f.submit(0, 300);
  ASSERT_TRUE(f.run_until_delivered(300));
  EXPECT_EQ(f.times.size(), 300u);
  EXPECT_TRUE(f.in_order());
  EXPECT_FALSE(f.wrong_thread) << "deliver ran off the event loop";
  for (const std::size_t n : f.particles) EXPECT_EQ(n, 5u);
  const daemon::LiveLocaliserStats s = f.live->stats();
  EXPECT_EQ(s.submitted, 300u);
  EXPECT_EQ(s.delivered, 300u);
  EXPECT_EQ(s.degradations, 0u);
  EXPECT_FALSE(s.off);
  EXPECT_GT(s.weighed, 0u) << "the room's returns weighed the particles";
}

// Hundreds of particles, and rays coming faster than they can weigh one: the filter halves its
// particles (800, 400, 200) and then, below min_particles, switches off, rather than fall
// further behind; every ray still comes back, in order.
TEST(LiveLocaliser, HalvesItsParticlesThenSwitchesOffWhenItCannotKeepUp) {
  loc::LiveLocaliseConfig limits;
  limits.max_lag_s = 0.05;
  limits.min_particles = 150;
  Live f(800, limits);
  f.live->start();
  // 500 rays a second, as a sonar would hand them over, until it is off: each costs 200
  // particles far more than the 2 ms until the next.
  int rays = 0;
  const auto give_up = std::chrono::steady_clock::now() + 60s;
  while (!f.live->stats().off && std::chrono::steady_clock::now() < give_up) {
    f.submit(rays++, 1);
    f.io.poll();
    f.io.restart();
    std::this_thread::sleep_for(2ms);
  }
  ASSERT_TRUE(f.run_until_delivered(static_cast<std::size_t>(rays)));
  EXPECT_TRUE(f.in_order());
  const daemon::LiveLocaliserStats s = f.live->stats();
  EXPECT_TRUE(s.off);
  EXPECT_EQ(s.particles, 0u);
  EXPECT_EQ(s.degradations, 3u) << "800 -> 400 -> 200 -> off";
  EXPECT_EQ(f.particles.front(), 800u);
  EXPECT_EQ(f.particles.back(), 0u);
  // The counts only ever fall, by halves.
  for (std::size_t i = 1; i < f.particles.size(); ++i) {
    const std::size_t a = f.particles[i - 1], b = f.particles[i];
    EXPECT_TRUE(b == a || b == a / 2 || b == 0) << a << " -> " << b;
  }
}

// A burst of rays handed over at once (the pose estimator releasing what waited for a fix, or
// the machine stalling the filter's thread) makes the last of them wait far longer than
// max_lag_s, but the filter works it off, the rays waiting falling all the while: that is not
// a filter too slow for the sonar, and it keeps its particles. Nor is a second stall later,
// after the first burst was worked off: it is judged on its own.
TEST(LiveLocaliser, ABurstItWorksOffIsNotFallingBehind) {
  loc::LiveLocaliseConfig limits;
  limits.max_lag_s = 0.01;
  Live f(20, limits);
  // The first ray holds the filter until all 300 are in (a loop thread descheduled mid-burst
  // would otherwise make it two bursts); then the last one holds it, stalled.
  f.hold_at = room_ping(0).ray.time_ns;
  f.live->start();
  f.submit(0, 300);
  ASSERT_TRUE(f.wait_for_holds(1));
  f.hold_at = room_ping(299).ray.time_ns;
  ASSERT_TRUE(f.wait_for_holds(2));
  EXPECT_GT(f.live->stats().max_lag_s, 5.0 * limits.max_lag_s) << "it took longer than the bound";
  // More rays than ever waited at one look while the burst was worked off arrive during the
  // stall: they wait past the bound, and are judged from here, not against the burst's looks.
  f.submit(300, 30);
  std::this_thread::sleep_for(std::chrono::duration<double>(5.0 * limits.max_lag_s));
  f.hold_at = -1;
  ASSERT_TRUE(f.run_until_delivered(330));
  EXPECT_TRUE(f.in_order());
  const daemon::LiveLocaliserStats s = f.live->stats();
  EXPECT_EQ(s.degradations, 0u);
  EXPECT_FALSE(s.off);
  EXPECT_EQ(f.particles.back(), 20u);
}

// Shutdown while rays wait: stop() corrects them by the prediction alone and delivers them all
// before it returns, without the loop running.
TEST(LiveLocaliser, StopDeliversEveryRayStillWaiting) {
  loc::LiveLocaliseConfig limits;
  limits.max_lag_s = 600.0;
  Live f(100, limits);
  f.live->start();
  f.submit(0, 200);
  f.live->stop();
  f.io.poll();  // handlers posted before the stop find nothing left to deliver
  EXPECT_EQ(f.times.size(), 200u);
  EXPECT_TRUE(f.in_order());
  const daemon::LiveLocaliserStats s = f.live->stats();
  EXPECT_EQ(s.delivered, 200u);
  EXPECT_EQ(s.waiting, 0u);
  // A ray submitted after the stop comes back at once.
  f.submit(200, 1);
  EXPECT_EQ(f.times.size(), 201u);
  EXPECT_TRUE(f.in_order());
}
