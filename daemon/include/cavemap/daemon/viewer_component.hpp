#pragma once
// The live viewer in cavemapd (docs/viewer.md): the page and the Foxglove WebSocket server
// (api.http), and the acquisition log's Foxglove channels (acquisition_log.foxglove): the ROV,
// its track and the sonar beam as foxglove.SceneUpdate, positions as foxglove.LocationFix, and
// every foxglove_map_interval_s the map as foxglove.PointCloud and a slice as foxglove.Grid, so
// a recorded dive opens in Lichtblick as it looked live.
//
// Fed on the event loop: the placed rays, corrected when the filter runs live (on_placed_ray,
// connected in App::make_components) and the bus's GPS fixes. Map clouds for the log are built on a
// thread of the component's own, from snapshots; the loop only hands the result to the log.

#include <chrono>
#include <functional>
#include <memory>
#include <optional>

#include <spdlog/logger.h>
#include <boost/asio/steady_timer.hpp>
#include <nlohmann/json.hpp>

#include "cavemap/daemon/component.hpp"
#include "cavemap/drivers/bus.hpp"
#include "cavemap/mapping/placed_ray.hpp"
#include "cavemap/mapping/pose/pose_pipeline.hpp"
#include "cavemap/mapping/work_thread.hpp"
#include "cavemap/viewer/live_model.hpp"
#include "cavemap/viewer/viewer_server.hpp"

namespace cavemap::daemon {

class AcquisitionLog;
class FillService;
class MapWorker;

class ViewerComponent final : public Component {
 public:
  // `map` and `fill` may be null (no map); `status` gives the STATUS object for the page's
  // device panel.
  ViewerComponent(AppContext& context, MapWorker* map, FillService* fill,
                  std::function<nlohmann::json()> status, AcquisitionLog& log);
  ~ViewerComponent() override;

  [[nodiscard]] std::string_view name() const override { return "viewer"; }
  void start() override;
  void stop() override;
  [[nodiscard]] std::optional<nlohmann::json> status() const override;

  // A ray as the map gets it, with the state it was placed with (the pose estimator's, or the
  // localisation filter's corrected one) and the local frame, for the ROV's latitude and
  // longitude.
  void on_placed_ray(const mapping::PlacedRay& ray, const mapping::pose::RovState& state,
                     const std::optional<mapping::pose::LocalFrame>& frame);

  [[nodiscard]] const viewer::LiveModel& live() const { return live_; }
  [[nodiscard]] std::uint16_t http_port() const { return server_ ? server_->port() : 0; }

 private:
  void on_record(std::string_view device, const protocol::Record& record);
  void log_live(std::int64_t utc_ns);
  void arm_map_timer();
  void log_map();

  AppContext& context_;
  MapWorker* map_;
  AcquisitionLog& log_;
  std::shared_ptr<spdlog::logger> journal_;
  viewer::LiveModel live_;
  std::unique_ptr<viewer::ViewerServer> server_;
  std::optional<drivers::Bus::SubscriptionId> subscription_;
  bool running_ = false;
  // The log's Foxglove channels.
  bool log_foxglove_ = false;
  double beam_width_deg_ = 3.0;
  mapping::WorkThread log_work_{2, "viewer"};
  std::unique_ptr<boost::asio::steady_timer> map_timer_;
  std::shared_ptr<bool> alive_ = std::make_shared<bool>(true);  // for results posted back
  std::chrono::steady_clock::time_point last_scene_{}, last_location_{}, last_track_{};
  std::uint64_t logged_map_version_ = 0, logged_map_lineage_ = 0;
  bool map_job_running_ = false;
  std::uint64_t scenes_logged_ = 0, clouds_logged_ = 0, fixes_logged_ = 0;
  std::size_t last_cloud_points_ = 0;
  int last_cloud_factor_ = 1;
};

}  // namespace cavemap::daemon
