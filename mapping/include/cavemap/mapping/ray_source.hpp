#pragma once
// Where placed rays come from: the step between the records on the bus and the beam model.
//
// A RaySource is fed every record and emits placed rays through a sink. FixedPoseRaySource places
// every ping with one configured ROV pose (map.fixed_pose): cavemapd's ray road uses it when
// pose.enabled is false (a tripod, a bench test), and `cavemap map` on a raw sonar capture. With
// pose on, the pose estimator places the rays itself (docs/pose.md) and hands them to the ray
// road. A source may hold rays back until the measurements around their time have arrived, so it
// emits through a sink rather than returning one ray per ping.

#include <cmath>
#include <cstdint>
#include <functional>
#include <limits>
#include <optional>
#include <string_view>

#include "cavemap/mapping/placed_ray.hpp"
#include "cavemap/mapping/vec3.hpp"
#include "cavemap/protocol/records.hpp"

namespace cavemap::mapping {

class RaySource {
 public:
  using Sink = std::function<void(PlacedRay&&)>;
  virtual ~RaySource() = default;
  // Every record, in bus order. Emits zero or more rays.
  virtual void on_record(std::string_view device, const protocol::Record& record,
                         const Sink& sink) = 0;
  // End of input: emit whatever is still held.
  virtual void flush(const Sink& /*sink*/) {}
  // Pings that could not be placed (and why is logged by the source).
  [[nodiscard]] virtual std::uint64_t rejected() const { return 0; }
};

// The ROV's pose in the local frame (x east, y north, z up; heading clockwise from north, the
// compass convention; pitch and roll zero, as in the thesis §1.2).
struct FixedPose {
  Vec3 position;
  double heading_deg = 0.0;
  // Where the water surface is in this frame, if known: nothing above it is water.
  double water_surface_z = std::numeric_limits<double>::quiet_NaN();
  friend bool operator==(const FixedPose& a, const FixedPose& b) {
    const bool same_surface = (std::isnan(a.water_surface_z) && std::isnan(b.water_surface_z)) ||
                              a.water_surface_z == b.water_surface_z;
    return a.position == b.position && a.heading_deg == b.heading_deg && same_surface;
  }
};

// A ping placed with the ROV level at `pose`, with the ping's own mounting (head_geometry.hpp);
// the bin length is the ping's (from ADInterval, docs/protocols/seanet.md), or range / bins if it
// has none.
// nullopt for a ping with no bins or no usable bin length.
[[nodiscard]] std::optional<PlacedRay> place_ping(const protocol::SonarPing& ping,
                                                  const FixedPose& pose);

class FixedPoseRaySource final : public RaySource {
 public:
  explicit FixedPoseRaySource(FixedPose pose) : pose_(pose) {}
  void on_record(std::string_view device, const protocol::Record& record,
                 const Sink& sink) override;
  [[nodiscard]] std::uint64_t rejected() const override { return rejected_; }

 private:
  FixedPose pose_;
  std::uint64_t rejected_ = 0;
};

}  // namespace cavemap::mapping
