#include "cavemap/daemon/app.hpp"

#include <cctype>
#include <chrono>
#include <csignal>
#include <filesystem>
#include <system_error>
#include <vector>

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include "cavemap/daemon/acquisition_log.hpp"
#include "cavemap/daemon/fill_service.hpp"
#include "cavemap/daemon/localise_stage.hpp"
#include "cavemap/daemon/map_api.hpp"
#include "cavemap/daemon/map_worker.hpp"
#include "cavemap/daemon/nmea_output.hpp"
#include "cavemap/daemon/pose_component.hpp"
#include "cavemap/daemon/ray_road.hpp"
#include "cavemap/daemon/storage_guard.hpp"
#include "cavemap/daemon/usb_hotplug.hpp"
#include "cavemap/daemon/viewer_component.hpp"
#include "cavemap/drivers/clock.hpp"
#include "cavemap/mapping/map_file.hpp"
#include "cavemap/mapping/placed_ray_codec.hpp"
#include "cavemap/protocol/acqlog/channel_layout.hpp"
#include "cavemap/protocol/api/port_file.hpp"
#include "cavemap/protocol/api/version.hpp"
#include "cavemap/protocol/common/log.hpp"
#include "cavemap/protocol/record_json.hpp"
#include "pose_track_log.hpp"

#ifndef CAVEMAP_VERSION
#define CAVEMAP_VERSION "0.0.0"
#endif

namespace cavemap::daemon {
namespace {

// docs/api.md, "Which port": the port the API got, for the clients of a daemon on api.port 0.
void write_port_file(const std::filesystem::path& state_dir, unsigned port, spdlog::logger& log) {
  const std::string text = protocol::api::format_port_file(port);
  const std::vector<std::uint8_t> bytes(text.begin(), text.end());
  const auto w = mapping::write_file_atomically(state_dir / protocol::api::kPortFileName, bytes);
  if (!w) log.warn("cannot tell the API's port in the state directory: {}", w.error());
}

}  // namespace

App::App(DaemonConfig config)
    : config_(std::move(config)),
      log_(log::get("core")),
      signals_(io_, SIGTERM, SIGINT, SIGHUP),
      watchdog_timer_(io_),
      status_timer_(io_),
      started_(std::chrono::steady_clock::now()) {}

App::~App() = default;

int App::run() {
  log_->info("cavemapd {} starting; state directory {}", CAVEMAP_VERSION,
             config_.state_dir.string());
  std::error_code ec;
  std::filesystem::create_directories(config_.state_dir, ec);
  if (ec) {
    // Not fatal: acquisition and the API still run; what needs the directory reports its fault.
    log_->error("cannot create state directory {}: {}", config_.state_dir.string(), ec.message());
  }

  wait_for_signals();
  const nlohmann::json greeting = {{"class", "VERSION"},
                                   {"release", CAVEMAP_VERSION},
                                   {"proto_major", protocol::api::kProtoMajor},
                                   {"proto_minor", protocol::api::kProtoMinor}};
  api_ = std::make_unique<ApiServer>(io_, config_.api, greeting);
  api_->on_listening([this](unsigned port) { write_port_file(config_.state_dir, port, *log_); });
  // The API's port first: a daemon nobody can reach must not open the devices (and take the
  // bytes of the one that can). systemd restarts it after RestartSec.
  if (auto listening = api_->listen(); !listening) {
    log_->critical("{}; not starting", listening.error());
    return 1;
  }
  watch_ = std::make_unique<WatchHub>(*api_);
  const auto& log_dir = config_.acquisition_log.directory;
  storage_ = std::make_unique<StorageGuard>(
      config_.state_dir, log_dir.is_absolute() ? log_dir : config_.state_dir / log_dir,
      config_.acquisition_log.enabled ? config_.acquisition_log.min_free_bytes : 0);
  context_ = std::make_unique<AppContext>(AppContext{io_, config_, bus_, raw_sink_, *api_, *watch_,
                                                     [this](std::string_view device) {
                                                       for (auto& s : sessions_) {
                                                         if (s->name() == device) s->kick();
                                                       }
                                                     },
                                                     storage_.get()});
  keep_environment();
  feed_watch_streams();
  register_commands();
  // Components first (the log must be listening before the first byte arrives), then devices.
  make_components();
  for (auto& c : components_) c->start();
  start_devices();
  api_->start();

  notifier_.ready(status_line());
  log_->info("ready: {}", status_line());
  arm_watchdog();
  arm_status_timer();

  io_.run();
  log_->info("stopped");
  spdlog::apply_all([](const std::shared_ptr<spdlog::logger>& l) { l->flush(); });
  return 0;
}

namespace {

// The viewer's hook on the ray path: each placed ray and the pose it was placed with, for the
// ROV marker, its track and the beam (the page, Foxglove clients, the log's Foxglove channels).
// With the filter live, they are the corrected rays and states, as the map gets them.
void connect_pose_to_viewer(PoseComponent& pose, LocaliseStage* filter, ViewerComponent& viewer) {
  const mapping::pose::PosePipeline& pipeline = pose.pipeline();
  if (filter != nullptr) {
    filter->add_listener(
        [&pipeline, &viewer](const mapping::PlacedRay& ray, const mapping::pose::RovState& state) {
          viewer.on_placed_ray(ray, state, pipeline.estimator().frame());
        });
    return;
  }
  pose.add_ray_sink([&pipeline, &viewer](const mapping::PlacedRay& ray) {
    const auto& state = pipeline.last_placed_state();
    if (state) viewer.on_placed_ray(ray, *state, pipeline.estimator().frame());
  });
}

}  // namespace

void App::make_components() {
  // In start order; App::stop() stops them in reverse: the pose estimator first (it flushes its
  // waiting rays into a running map worker), the map worker next (it integrates and saves
  // them), the acquisition log last (it records everything the others did).
  auto log = std::make_unique<AcquisitionLog>(*context_);
  AcquisitionLog* acquisition_log = log.get();
  components_.push_back(std::move(log));
  components_.push_back(std::make_unique<UsbHotplug>(*context_));
  MapWorker* map = nullptr;
  FillService* fill = nullptr;
  if (config_.map.enabled) {
    // The map's single writer: it only integrates what the ray road hands it.
    auto worker = std::make_unique<MapWorker>(*context_);
    map = worker.get();
    if (config_.pose.enabled) continue_map_frame(*map);
    components_.push_back(std::move(worker));
    // The API's fill request, on the map worker's snapshots (docs/fill.md).
    auto fill_service =
        std::make_unique<FillService>(*context_, config_.map, [map] { return map->snapshot(); });
    fill = fill_service.get();
    components_.push_back(std::move(fill_service));
  }
  // The map's API requests (map_info, slice, changes, snapshot); without a map they say so.
  components_.push_back(std::make_unique<MapApi>(*context_, map));
  // The live viewer (docs/viewer.md): the page, Foxglove clients, the log's Foxglove channels.
  auto viewer = std::make_unique<ViewerComponent>(
      *context_, map, fill, [this] { return status_json(); }, *acquisition_log);
  ViewerComponent* live_viewer = viewer.get();
  components_.push_back(std::move(viewer));
  // The ray road (ray_road.hpp): every placed ray is read, logged and integrated there. Without
  // the pose estimator it places every ping at map.fixed_pose itself (a tripod, a bench test).
  auto road = std::make_unique<RayRoad>(
      *context_, map, *acquisition_log,
      config_.pose.enabled ? nullptr
                           : std::make_unique<mapping::FixedPoseRaySource>(config_.map.fixed_pose));
  RayRoad* rays = road.get();
  components_.push_back(std::move(road));
  if (config_.pose.enabled) {
    auto pose = std::make_unique<PoseComponent>(*context_);
    LocaliseStage* filter = nullptr;
    if (config_.localise.live.enabled) {
      // The filter between the pose estimator and the road (localise_stage.hpp): after the road
      // in start order, so that it stops first and delivers every ray to it.
      auto stage = std::make_unique<LocaliseStage>(*context_, map, *rays, *acquisition_log,
                                                   pose->pipeline());
      filter = stage.get();
      components_.push_back(std::move(stage));
      pose->add_ray_sink([filter, &estimator = pose->pipeline()](const mapping::PlacedRay& ray) {
        filter->on_ray(ray, *estimator.last_placed_state());
      });
    } else {
      pose->add_ray_sink([rays](const mapping::PlacedRay& ray) { rays->on_ray(ray); });
    }
    pose->add_anchor_listener([rays](const mapping::pose::GeoAnchor& a) {
      rays->on_anchor(mapping::GeoAnchor{a.lat_deg, a.lon_deg, a.height_m});
    });
    connect_pose_to_viewer(*pose, filter, *live_viewer);
    log_pose_track(*pose, *acquisition_log);
    // The ROV's position for chart plotters (docs/georeferencing.md), corrected when the filter
    // runs; after the pose estimator in start order, so it stops first.
    PositionSource position =
        filter == nullptr
            ? estimated_position_of(*pose)
            : estimated_position_of(*pose, [filter](const mapping::pose::RovState& estimated) {
                return filter->corrected_now(estimated);
              });
    components_.push_back(std::move(pose));
    if (config_.nmea.enabled) {
      components_.push_back(std::make_unique<NmeaOutput>(*context_, std::move(position)));
    }
  }
}

void App::continue_map_frame(const MapWorker& map) {
  // A map continued from its save is in the frame of the dive that began it: the pose
  // estimator must use that origin, not the first fix of this run, or the new rays would land
  // metres off. A configured pose.anchor wins (the map worker warns if they differ).
  if (config_.pose.anchor) return;
  const auto& a = map.anchor();
  if (!a || map.stats().loaded_from.empty()) return;
  mapping::pose::GeoAnchor anchor;
  anchor.lat_deg = a->lat_deg;
  anchor.lon_deg = a->lon_deg;
  anchor.height_m = a->height_m;
  anchor.source = "map " + std::filesystem::path(map.stats().loaded_from).filename().string();
  config_.pose.anchor = anchor;
  log_->info("pose: continuing the frame of {} ({:.7f}, {:.7f})", map.stats().loaded_from,
             a->lat_deg, a->lon_deg);
}

void App::keep_environment() {
  bus_.subscribe([this](std::string_view device, const protocol::Record& record) {
    // The boat GPS's magnetic variation, for the ROV compass (a tether's GGA is not asked).
    if (device != "gps") return;
    const auto* fix = std::get_if<protocol::GnssFix>(&record);
    if (fix == nullptr || !fix->magvar_deg) return;
    environment_.magnetic_variation_deg = fix->magvar_deg;
    environment_.magnetic_variation_steady_ns = fix->time.steady_ns;
  });
}

void App::feed_watch_streams() {
  watch_->add_stream("device", 0, 0, "device state changes (DEVICE), every one");
  watch_->add_stream("ping", 20, 5, "sonar pings with their intensities (PING)");
  watch_->add_stream("telemetry", 10, 2, "ROV depth and heading (TELEMETRY)");
  watch_->add_stream("position", 10, 1, "GPS and tether fixes, headings, offsets (FIX, ...)");
  bus_.subscribe([this](std::string_view device, const protocol::Record& record) {
    const char* stream = std::visit(
        [](const auto& r) -> const char* {
          using T = std::decay_t<decltype(r)>;
          if constexpr (std::is_same_v<T, protocol::DeviceEvent>) return "device";
          if constexpr (std::is_same_v<T, protocol::SonarPing>) return "ping";
          if constexpr (std::is_same_v<T, protocol::RovTelemetry>) return "telemetry";
          if constexpr (std::is_same_v<T, protocol::GnssFix> ||
                        std::is_same_v<T, protocol::GnssHeading> ||
                        std::is_same_v<T, protocol::TetherOffset>) {
            return "position";
          }
          return nullptr;
        },
        record);
    if (stream == nullptr || !watch_->watched(stream)) return;
    nlohmann::json event = protocol::to_json(record);
    std::string cls = event["type"].get<std::string>();
    for (char& c : cls) c = static_cast<char>(std::toupper(static_cast<unsigned char>(c)));
    event.erase("type");
    event["class"] = std::string(std::string_view(stream) == "device" ? "DEVICE" : cls);
    event["device"] = device;
    const protocol::RxTime t = protocol::record_time(record);
    event["time"] = static_cast<double>(t.utc_ns) * 1e-9;
    watch_->publish(stream, event, t.steady_ns);
  });
}

void App::start_devices() {
  if (config_.devices.empty()) log_->warn("no devices enabled in the configuration");
  for (const drivers::DeviceConfig& d : config_.devices) {
    auto session = std::make_unique<drivers::DeviceSession>(
        io_, d.name, d.describe_link(), d.transport_factory(), d.make_driver(), raw_sink_, bus_,
        d.reopen, &environment_);
    log_->info("device {}: driver {} on {}", d.name, d.driver, d.describe_link());
    session->start();
    sessions_.push_back(std::move(session));
  }
}

void App::register_commands() {
  api_->add_command("version", [](const nlohmann::json&, ApiConnection& c) {
    c.send({{"class", "VERSION"},
            {"release", CAVEMAP_VERSION},
            {"proto_major", protocol::api::kProtoMajor},
            {"proto_minor", protocol::api::kProtoMinor}});
  });
  api_->add_command("status",
                    [this](const nlohmann::json&, ApiConnection& c) { c.send(status_json()); });
  api_->add_command("devices",
                    [this](const nlohmann::json&, ApiConnection& c) { c.send(devices_json()); });
}

nlohmann::json App::devices_json() const {
  nlohmann::json list = nlohmann::json::array();
  for (const auto& s : sessions_) list.push_back(drivers::to_json(s->status()));
  return {{"class", "DEVICES"}, {"devices", std::move(list)}};
}

nlohmann::json App::status_json() const {
  const double uptime =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - started_).count();
  nlohmann::json j = {{"class", "STATUS"},
                      {"release", CAVEMAP_VERSION},
                      {"uptime_s", uptime},
                      {"state_dir", config_.state_dir.string()},
                      {"devices", devices_json()["devices"]},
                      {"api",
                       {{"clients", api_ ? api_->client_count() : 0},
                        {"dropped_clients", api_ ? api_->dropped_clients() : 0},
                        {"evicted_clients", api_ ? api_->evicted_clients() : 0}}}};
  for (const auto& c : components_) {
    if (auto section = c->status()) j[std::string(c->name())] = std::move(*section);
  }
  return j;
}

std::string App::status_line() const {
  std::string line;
  for (const auto& s : sessions_) {
    if (!line.empty()) line += ", ";
    line += fmt::format("{} {}", s->name(), protocol::to_string(s->state()));
  }
  for (const auto& c : components_) {
    const std::string part = c->status_line();
    if (!part.empty()) line += (line.empty() ? "" : "; ") + part;
  }
  return line.empty() ? "no devices" : line;
}

void App::wait_for_signals() {
  signals_.async_wait([this](boost::system::error_code ec, int signo) {
    if (ec) return;
    if (signo == SIGHUP) {
      log_->info("SIGHUP: reopening log files");
      for (auto& c : components_) c->reopen_files();
      wait_for_signals();
      return;
    }
    request_stop(signo == SIGTERM ? "SIGTERM" : "SIGINT");
  });
}

void App::request_stop(std::string_view why) {
  if (stopping_) return;
  stopping_ = true;
  log_->info("{}: stopping", why);
  notifier_.stopping();
  watchdog_timer_.cancel();
  status_timer_.cancel();
  boost::system::error_code ignored;
  signals_.cancel(ignored);
  if (api_) api_->stop();
  std::error_code ec;
  std::filesystem::remove(config_.state_dir / protocol::api::kPortFileName, ec);
  for (auto& s : sessions_) s->stop();
  // Reverse order: the log, started first, stops last and records the devices' last words.
  for (auto it = components_.rbegin(); it != components_.rend(); ++it) {
    // Each component's stop is timed: a slow stop is its own work (a map saved, a log closed),
    // never a client, and the journal says whose.
    const auto t0 = std::chrono::steady_clock::now();
    (*it)->stop();
    const std::chrono::duration<double, std::milli> took = std::chrono::steady_clock::now() - t0;
    log_->info("stopped {} in {:.0f} ms", (*it)->name(), took.count());
  }
  // Everything above is synchronous; what is still queued on the loop is cancellations only.
  io_.stop();
}

void App::arm_watchdog() {
  const auto interval = notifier_.watchdog_interval();
  if (!interval) return;
  // Ping from the loop itself at half the interval: if the loop sticks, the pings stop and
  // systemd restarts the daemon.
  notifier_.watchdog();
  watchdog_timer_.expires_after(*interval / 2);
  watchdog_timer_.async_wait([this](boost::system::error_code ec) {
    if (!ec) arm_watchdog();
  });
}

void App::arm_status_timer() {
  status_timer_.expires_after(config_.status_interval);
  status_timer_.async_wait([this](boost::system::error_code ec) {
    if (ec) return;
    notifier_.status(status_line());
    arm_status_timer();
  });
}

}  // namespace cavemap::daemon
