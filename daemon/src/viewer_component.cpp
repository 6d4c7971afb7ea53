#include "cavemap/daemon/viewer_component.hpp"

#include <algorithm>
#include <atomic>

#include <boost/asio/post.hpp>
#include <boost/asio/steady_timer.hpp>

#include "cavemap/daemon/acquisition_log.hpp"
#include "cavemap/daemon/config.hpp"
#include "cavemap/daemon/fill_service.hpp"
#include "cavemap/daemon/map_worker.hpp"
#include "cavemap/drivers/clock.hpp"
#include "cavemap/mapping/map_slice.hpp"
#include "cavemap/protocol/common/log.hpp"
#include "cavemap/viewer/foxglove_messages.hpp"

#ifndef CAVEMAP_VERSION
#define CAVEMAP_VERSION "0.0.0"
#endif

namespace cavemap::daemon {
namespace {

namespace fox = viewer::foxglove;
using Clock = std::chrono::steady_clock;

// How often the log gets each live channel: enough to follow the ROV and the sweep of the
// beam when a dive is played back, far below what the page gets.
constexpr auto kSceneInterval = std::chrono::milliseconds(200);
constexpr auto kLocationInterval = std::chrono::seconds(1);
constexpr auto kTrackInterval = std::chrono::seconds(15);
constexpr std::size_t kSceneBeams = 16;
constexpr std::size_t kMaxLogCloudPoints = 250'000;
// The plan slice logged at stop is read on the loop while the daemon stops: an eighth of the
// served bound (2,048 × 2,048 cells, a 205 m square at 0.1 m; about 0.1 s), so SIGTERM still
// stops within a second. A wider map's last periodic slice stands.
constexpr std::uint64_t kMaxStopGridCells = std::uint64_t{1} << 22;
constexpr double kGpsSigmaPerHdop = 3.0;  // metres of 1-sigma per unit of HDOP

// A derived message's log times: its own UTC time, and the monotonic time it was logged.
protocol::RxTime log_time(std::int64_t utc_ns) {
  return {drivers::now().steady_ns, utc_ns};
}

struct MapMessages {
  std::string cloud, grid;
  std::size_t points = 0;
  int factor = 1;
};

// The slice reads at most `max_cells` cells (none when the plane holds more) and stops when
// `cancel` is raised.
MapMessages build_map_messages(const mapping::MapSnapshot& snap, std::int64_t utc_ns,
                               std::optional<double> depth, std::size_t max_points,
                               std::uint64_t max_cells, const std::atomic<bool>* cancel) {
  MapMessages out;
  fox::CloudOptions options;
  options.max_points = max_points;
  options.cancel = cancel;
  fox::Cloud cloud = fox::point_cloud(snap, utc_ns, options);
  out.cloud = std::move(cloud.json);
  out.points = cloud.points;
  out.factor = cloud.factor;
  if (const auto box = mapping::known_cell_box(snap)) {
    out.grid = fox::depth_grid(snap, *box, depth, utc_ns, max_cells, cancel);
  }
  return out;
}

}  // namespace

ViewerComponent::ViewerComponent(AppContext& context, MapWorker* map, FillService* fill,
                                 std::function<nlohmann::json()> status, AcquisitionLog& log)
    : context_(context), map_(map), log_(log), journal_(log::get("viewer")) {
  const DaemonConfig& config = context.config;
  beam_width_deg_ = config.map.beam.in_plane_width_deg;
  log_foxglove_ = config.acquisition_log.enabled && config.acquisition_log.foxglove;
  if (config.api.http.enabled) {
    viewer::ViewerSources sources;
    if (map != nullptr) sources.map = [map] { return map->snapshot(); };
    if (fill != nullptr) sources.fill = [fill] { return fill->last_layer(); };
    sources.status = std::move(status);
    sources.info = {{"release", CAVEMAP_VERSION}, {"mode", "live"}, {"source", "cavemapd"}};
    sources.beam_width_deg = beam_width_deg_;
    server_ = std::make_unique<viewer::ViewerServer>(context.io, config.api.http,
                                                     std::move(sources), live_);
  }
}

ViewerComponent::~ViewerComponent() {
  stop();
}

void ViewerComponent::start() {
  if (running_) return;
  running_ = true;
  subscription_ =
      context_.bus.subscribe([this](std::string_view device, const protocol::Record& record) {
        on_record(device, record);
      });
  if (server_) server_->start();
  if (log_foxglove_ && map_ != nullptr &&
      context_.config.acquisition_log.foxglove_map_interval.count() > 0) {
    log_work_.start();
    map_timer_ = std::make_unique<boost::asio::steady_timer>(context_.io);
    arm_map_timer();
  }
}

void ViewerComponent::stop() {
  if (!running_) return;
  running_ = false;
  *alive_ = false;
  if (subscription_) context_.bus.unsubscribe(*subscription_);
  subscription_.reset();
  if (server_) {
    // Clients are dropped, never waited for: the journal says how long that took.
    const std::size_t open = server_->connections();
    const auto t0 = Clock::now();
    server_->stop();
    const std::chrono::duration<double, std::milli> took = Clock::now() - t0;
    journal_->info("http server stopped in {:.0f} ms, {} connections closed", took.count(), open);
  }
  if (map_timer_) map_timer_->cancel();
  log_work_.stop();
  // The map as it ends, so a log played back shows the finished map (bounded work: a capped
  // cloud), unless it was logged already.
  if (log_foxglove_ && map_ != nullptr &&
      context_.config.acquisition_log.foxglove_map_interval.count() > 0) {
    if (auto snap = map_->snapshot(); snap && (snap->version() != logged_map_version_ ||
                                               snap->lineage() != logged_map_lineage_)) {
      const std::int64_t t = drivers::now().utc_ns;
      std::optional<double> depth;
      if (live_.pose()) depth = live_.pose()->state.position.z;
      const MapMessages m =
          build_map_messages(*snap, t, depth, kMaxLogCloudPoints, kMaxStopGridCells, nullptr);
      log_.log_json(fox::kMapPoints.topic, fox::kPointCloud, fox::schema(fox::kPointCloud),
                    log_time(t), m.cloud);
      if (!m.grid.empty()) {
        log_.log_json(fox::kMapSlice.topic, fox::kGrid, fox::schema(fox::kGrid), log_time(t),
                      m.grid);
      }
      ++clouds_logged_;
    }
  }
}

void ViewerComponent::on_placed_ray(const mapping::PlacedRay& ray,
                                    const mapping::pose::RovState& state,
                                    const std::optional<mapping::pose::LocalFrame>& frame) {
  viewer::PoseSample p;
  p.utc_ns = ray.time_ns;
  p.state = state;
  if (frame) {
    const mapping::pose::Geodetic g = frame->to_geodetic(state.position);
    p.lat_deg = g.lat_deg;
    p.lon_deg = g.lon_deg;
  }
  live_.add_pose(p);
  live_.add_beam(ray);
  if (log_foxglove_) log_live(ray.time_ns);
}

void ViewerComponent::log_live(std::int64_t utc_ns) {
  const auto now = Clock::now();
  if (now - last_scene_ >= kSceneInterval) {
    last_scene_ = now;
    auto beams = live_.beams_since(0);
    if (beams.size() > kSceneBeams) beams.erase(beams.begin(), beams.end() - kSceneBeams);
    const viewer::PoseSample* pose = live_.pose() ? &*live_.pose() : nullptr;
    log_.log_json(fox::kPoseScene.topic, fox::kSceneUpdate, fox::schema(fox::kSceneUpdate),
                  log_time(utc_ns), fox::pose_scene(pose, beams, beam_width_deg_, utc_ns).dump());
    ++scenes_logged_;
  }
  if (now - last_location_ >= kLocationInterval && live_.pose() && live_.pose()->lat_deg) {
    last_location_ = now;
    const viewer::PoseSample& s = *live_.pose();
    log_.log_json(
        fox::kPoseLocation.topic, fox::kLocationFix, fox::schema(fox::kLocationFix),
        log_time(utc_ns),
        fox::location_fix(*s.lat_deg, *s.lon_deg, s.state.position.z, s.state.sigma_horizontal_m,
                          s.state.sigma_vertical_m, false, utc_ns)
            .dump());
  }
  if (now - last_track_ >= kTrackInterval) {
    last_track_ = now;
    log_.log_json(fox::kPoseTrack.topic, fox::kSceneUpdate, fox::schema(fox::kSceneUpdate),
                  log_time(utc_ns), fox::track_scene(live_.track(), utc_ns).dump());
  }
}

void ViewerComponent::on_record(std::string_view device, const protocol::Record& record) {
  if (device != "gps") return;  // the boat's receiver (a tether's GGA is the ROV's, not a fix)
  const auto* fix = std::get_if<protocol::GnssFix>(&record);
  if (fix == nullptr || !fix->valid || !fix->lat_deg || !fix->lon_deg) return;
  viewer::GpsSample s;
  s.utc_ns = fix->time.utc_ns;
  s.lat_deg = *fix->lat_deg;
  s.lon_deg = *fix->lon_deg;
  s.alt_m = fix->alt_msl_m.value_or(0.0);
  s.hdop = fix->hdop;
  s.quality = fix->quality.value_or(0);
  live_.add_fix(s);
  if (!log_foxglove_) return;
  const double sigma = s.hdop ? *s.hdop * kGpsSigmaPerHdop : -1.0;
  log_.log_json(fox::kGpsLocation.topic, fox::kLocationFix, fox::schema(fox::kLocationFix),
                fix->time,
                fox::location_fix(s.lat_deg, s.lon_deg, s.alt_m, sigma,
                                  sigma < 0 ? -1.0 : 2.0 * sigma, true, s.utc_ns)
                    .dump());
  ++fixes_logged_;
}

void ViewerComponent::arm_map_timer() {
  map_timer_->expires_after(context_.config.acquisition_log.foxglove_map_interval);
  map_timer_->async_wait([this](boost::system::error_code ec) {
    if (ec || !running_) return;
    log_map();
    arm_map_timer();
  });
}

void ViewerComponent::log_map() {
  if (map_job_running_) return;
  auto snap = map_->snapshot();
  if (!snap || (snap->version() == logged_map_version_ && snap->lineage() == logged_map_lineage_)) {
    return;
  }
  // The cloud must fit the log's queue with room to spare (JSON base64: ~22 bytes a point).
  const std::size_t max_points = std::min<std::size_t>(
      kMaxLogCloudPoints, context_.config.acquisition_log.queue_bytes / 4 / 22);
  std::optional<double> depth;
  if (live_.pose()) depth = live_.pose()->state.position.z;
  map_job_running_ = true;
  boost::asio::io_context& io = context_.io;
  const bool queued = log_work_.submit([this, alive = alive_, snap, depth, max_points, &io] {
    const std::int64_t t = drivers::now().utc_ns;
    auto m = std::make_shared<MapMessages>(build_map_messages(
        *snap, t, depth, max_points, mapping::kMaxServedSliceCells, log_work_.cancel_flag()));
    boost::asio::post(io,
                      [this, alive, m, t, version = snap->version(), lineage = snap->lineage()] {
                        if (!*alive) return;
                        map_job_running_ = false;
                        log_.log_json(fox::kMapPoints.topic, fox::kPointCloud,
                                      fox::schema(fox::kPointCloud), log_time(t), m->cloud);
                        if (!m->grid.empty()) {
                          log_.log_json(fox::kMapSlice.topic, fox::kGrid, fox::schema(fox::kGrid),
                                        log_time(t), m->grid);
                        }
                        logged_map_version_ = version;
                        logged_map_lineage_ = lineage;
                        last_cloud_points_ = m->points;
                        last_cloud_factor_ = m->factor;
                        ++clouds_logged_;
                      });
  });
  if (!queued) map_job_running_ = false;
}

std::optional<nlohmann::json> ViewerComponent::status() const {
  nlohmann::json j;
  j["http"] = server_ ? server_->status() : nlohmann::json{{"enabled", false}};
  j["track_points"] = live_.track().size();
  j["log_channels"] = {{"enabled", log_foxglove_},
                       {"scenes", scenes_logged_},
                       {"clouds", clouds_logged_},
                       {"gps_fixes", fixes_logged_},
                       {"last_cloud_points", last_cloud_points_},
                       {"last_cloud_factor", last_cloud_factor_}};
  return j;
}

}  // namespace cavemap::daemon
