#pragma once
// cavemapd's pose estimator (docs/pose.md): listens to every record on the bus, places each
// sonar ping with the ROV's state at its time, and hands the placed rays to whoever registered
// a sink (the map worker). The STATUS reply's "pose" section and the `pose` command show the
// state, its sigma, the anchor and the counts.
//
// Connecting the map worker (in App::make_components, once both exist):
//
//   auto pose = std::make_unique<PoseComponent>(*context_);
//   pose->add_ray_sink([worker = map.get()](const mapping::PlacedRay& ray) { worker->submit(ray);
//   }); pose->add_anchor_listener([worker = map.get()](const mapping::pose::GeoAnchor& a) { ... });
//
// Sinks and listeners run on the event-loop thread and must not block.

#include <functional>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <boost/asio/steady_timer.hpp>
#include <nlohmann/json.hpp>

#include "cavemap/daemon/component.hpp"
#include "cavemap/drivers/bus.hpp"
#include "cavemap/mapping/pose/pose_pipeline.hpp"

namespace cavemap::daemon {

class PoseComponent : public Component {
 public:
  using AnchorListener = std::function<void(const mapping::pose::GeoAnchor&)>;

  explicit PoseComponent(AppContext& context);
  ~PoseComponent() override;

  [[nodiscard]] std::string_view name() const override { return "pose"; }
  void start() override;
  // Places every ray still waiting (nothing is lost at shutdown), then stops listening.
  void stop() override;
  [[nodiscard]] std::optional<nlohmann::json> status() const override;
  [[nodiscard]] std::string status_line() const override;

  // The map worker's hand-off: every placed ray, in ping order.
  void add_ray_sink(mapping::pose::RaySink sink);
  // Told the anchor once it is known (at once if it already is).
  void add_anchor_listener(AnchorListener listener);

  [[nodiscard]] const mapping::pose::PosePipeline& pipeline() const { return pipeline_; }
  // The reply to {"cmd":"pose"}: the status section with "class":"POSE".
  [[nodiscard]] nlohmann::json pose_json() const;

 private:
  void arm_timer();
  void tick();

  AppContext& context_;
  mapping::pose::PosePipeline pipeline_;
  boost::asio::steady_timer timer_;
  std::optional<drivers::Bus::SubscriptionId> subscription_;
  std::vector<AnchorListener> anchor_listeners_;
  bool running_ = false;
};

// The JSON shapes of the pose's parts (docs/api.md), shared with tools that show them.
[[nodiscard]] nlohmann::json to_json(const mapping::pose::GeoAnchor& anchor);
[[nodiscard]] nlohmann::json pose_status_json(const mapping::pose::PosePipeline& pipeline);

}  // namespace cavemap::daemon
