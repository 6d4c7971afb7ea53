#pragma once
// A world seen through a moving sonar head: what the simulated SeaNet head (sim::SeanetHead)
// asks its scene once per ping, answered from a world, the echo model and
// the head's pose at the ping's time.
//
// The head knows only its own frame: the ping's angle from its "ahead" (bearing 3200,
// positive to its right), the bin count and length, the time and a ping counter. The pose
// source turns the time into where the head is (a survey, `cavemap sim`, a test's fixed pose).
// WorldSonarView does the work and stands alone; WorldScene is the few lines that make it a
// sim::SonarScene.

#include <cstdint>
#include <functional>
#include <memory>
#include <span>

#include "cavemap/mapping/head_geometry.hpp"
#include "cavemap/sim/sonar_scene.hpp"
#include "cavemap/sim/world/echo_model.hpp"
#include "cavemap/sim/world/survey.hpp"

namespace cavemap::sim::world {

// The head's frame at a time (the time the head stamps its pings with: steady-clock ns).
using HeadPoseSource = std::function<mapping::HeadFrame(std::int64_t time_ns)>;

// A survey played from start_ns at `speed` times real time (survey time = speed * elapsed).
[[nodiscard]] HeadPoseSource survey_head_pose(std::shared_ptr<const Survey> survey,
                                              std::int64_t start_ns, double speed = 1.0);

class WorldSonarView {
 public:
  WorldSonarView(std::shared_ptr<const World> world, EchoModel echo, HeadPoseSource pose);

  // One ping: out.size() bins of bin_length_m, the beam at angle_rad from the head's ahead.
  // The noise is fixed by (echo seed, ping_index, bearing), so a replayed ping is identical.
  void render(double angle_rad, std::uint16_t bearing, double bin_length_m, std::int64_t time_ns,
              std::uint64_t ping_index, std::span<std::uint8_t> out) const;
  // Where that beam really was (the truth a test compares the pose estimator's ray with).
  [[nodiscard]] Beam beam(double angle_rad, std::int64_t time_ns) const;

  [[nodiscard]] const World& world() const { return *world_; }
  [[nodiscard]] const EchoModel& echo() const { return echo_; }

 private:
  std::shared_ptr<const World> world_;
  EchoModel echo_;
  HeadPoseSource pose_;
};

}  // namespace cavemap::sim::world

namespace cavemap::sim::world {

// The adapter: a world as the simulated head's scene.
class WorldScene final : public SonarScene {
 public:
  explicit WorldScene(WorldSonarView view) : view_(std::move(view)) {}
  void render(const SceneRequest& r, std::span<std::uint8_t> out) override {
    view_.render(r.angle_rad, r.bearing, r.bin_length_m, r.time_ns, r.ping_index, out);
  }
  [[nodiscard]] const WorldSonarView& view() const { return view_; }

 private:
  WorldSonarView view_;
};

}  // namespace cavemap::sim::world
