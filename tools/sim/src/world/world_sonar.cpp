#include "cavemap/sim/world/world_sonar.hpp"

#include <utility>

#include "cavemap/sim/world/random.hpp"

namespace cavemap::sim::world {

HeadPoseSource survey_head_pose(std::shared_ptr<const Survey> survey, std::int64_t start_ns,
                                double speed) {
  return [survey = std::move(survey), start_ns, speed](std::int64_t time_ns) {
    const double t = speed * static_cast<double>(time_ns - start_ns) * 1e-9;
    return survey->head_at(t);
  };
}

WorldSonarView::WorldSonarView(std::shared_ptr<const World> world, EchoModel echo,
                               HeadPoseSource pose)
    : world_(std::move(world)), echo_(std::move(echo)), pose_(std::move(pose)) {}

Beam WorldSonarView::beam(double angle_rad, std::int64_t time_ns) const {
  return beam_at(pose_(time_ns), angle_rad);
}

void WorldSonarView::render(double angle_rad, std::uint16_t bearing, double bin_length_m,
                            std::int64_t time_ns, std::uint64_t ping_index,
                            std::span<std::uint8_t> out) const {
  PingSpec spec;
  spec.bins = out.size();
  spec.bin_length_m = bin_length_m;
  spec.ping_id = hash_combine(ping_index, bearing);
  echo_.render(*world_, beam(angle_rad, time_ns), spec, out);
}

}  // namespace cavemap::sim::world
