#pragma once
// cavemapd's map worker: the map's single writer, on its own thread (docs/map.md).
//
// - Rays come only through submit(), from the ray road (ray_road.hpp: placed, read, logged), on
//   any thread, into a bounded queue; a full queue drops the ray and counts it, so a slow writer
//   never stalls acquisition.
// - The thread integrates them (mapping::MapBuilder: the sensor model `cavemap map` uses too),
//   publishes a snapshot for readers as soon as the map changed, at most every
//   map.publish_interval_ms (PublishPolicy), and saves one to state_dir/map.file every
//   map.save_interval_s and on stop; the file it replaces is kept as <file>.prev.
// - It continues from the saved map (or from <file>.prev if the newest is damaged; a damaged
//   file is renamed aside, never deleted), loaded when it is made, so the map's anchor is known
//   before the pose estimator starts (anchor()).
// - Readers (the API, exporters) take snapshot() and read it as long as they like, on any thread:
//   the writer takes no lock to update cells and never waits for them.

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <filesystem>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>

#include <spdlog/logger.h>

#include "cavemap/daemon/component.hpp"
#include "cavemap/daemon/publish_policy.hpp"
#include "cavemap/mapping/map_builder.hpp"
#include "cavemap/mapping/map_config.hpp"
#include "cavemap/mapping/octree_map.hpp"
#include "cavemap/mapping/snapshot_slot.hpp"

namespace cavemap::daemon {

// Figures for STATUS and tests; a consistent copy taken under the worker's lock.
struct MapWorkerStats {
  std::string state = "created";      // created, loading, running, stopped
  std::uint64_t rays_received = 0;    // accepted into the queue
  std::uint64_t rays_dropped = 0;     // queue full
  std::uint64_t rays_rejected = 0;    // the ray road could not place the ping (set_rejected)
  std::uint64_t rays_integrated = 0;  // through the beam model
  std::uint64_t rays_refused = 0;     // the beam model refused the geometry
  std::uint64_t cell_updates = 0;
  std::size_t queue_length = 0;
  std::size_t queue_capacity = 0;
  mapping::MapStats map;  // as of the last publication (known_cells refreshed every few s)
  std::uint64_t publications = 0;
  std::uint64_t rays_published = 0;  // integrated into the latest published snapshot
  // The gap the publish policy keeps between publications now (map.publish_interval_ms, more
  // when publishing a large map costs more).
  std::chrono::steady_clock::duration publish_interval{};
  std::uint64_t saves = 0;
  std::optional<std::chrono::system_clock::time_point> last_save;
  double last_save_ms = 0;
  std::uint64_t last_save_bytes = 0;
  std::string last_save_error;  // empty when the last save succeeded
  std::string loaded_from;      // the file the map continued from, if any
  std::string load_error;       // why a saved map could not be used, if one could not
};

class MapWorker final : public Component {
 public:
  // Reads context.config.map, and loads the saved map (state_dir/map.file) if there is one.
  explicit MapWorker(AppContext& context);
  // Explicit settings (tests).
  MapWorker(AppContext& context, mapping::MapConfig config);
  ~MapWorker() override;
  MapWorker(const MapWorker&) = delete;
  MapWorker& operator=(const MapWorker&) = delete;

  [[nodiscard]] std::string_view name() const override { return "map"; }
  void start() override;
  // Integrates what is queued, saves, and joins the thread.
  void stop() override;
  [[nodiscard]] std::optional<nlohmann::json> status() const override;
  [[nodiscard]] std::string status_line() const override;

  // A ray for the writer, from any thread. False (and counted) when the queue is full.
  bool submit(mapping::PlacedRay ray);
  // How many pings the road could not place so far (STATUS shows it with the map's rays).
  void set_rejected(std::uint64_t rejected);
  // The loaded map's anchor, if it has one: the frame a continued map is in.
  [[nodiscard]] const std::optional<mapping::GeoAnchor>& anchor() const { return loaded_anchor_; }
  // The local frame's geodetic origin, once the pose estimator knows it (any thread). A map
  // without an anchor takes it; a map that has one (continued from a save, or configured)
  // keeps its own, and a different one is logged: rays are then in the wrong frame.
  void set_anchor(const mapping::GeoAnchor& anchor);
  // The map as it was loaded (empty when there was none to continue), before any ray of this
  // run: what the live localiser's particles start from. Any thread.
  [[nodiscard]] const mapping::MapSnapshot& loaded_map() const { return loaded_map_; }
  // The latest published snapshot; nullptr until the first. Any thread.
  [[nodiscard]] std::shared_ptr<const mapping::MapSnapshot> snapshot() const {
    return slot_.latest();
  }
  [[nodiscard]] MapWorkerStats stats() const;
  [[nodiscard]] const std::filesystem::path& file() const { return file_; }
  [[nodiscard]] const mapping::MapConfig& config() const { return config_; }

 private:
  void run();
  void load();
  void integrate(std::deque<mapping::PlacedRay>& batch);
  void adopt_anchor(const mapping::GeoAnchor& anchor);
  void publish(bool count_cells);
  void save();

  AppContext& context_;
  mapping::MapConfig config_;
  std::shared_ptr<spdlog::logger> log_;
  std::filesystem::path file_;
  std::optional<mapping::GeoAnchor> loaded_anchor_;
  mapping::MapSnapshot loaded_map_;

  // The queue between the event loop and the writer.
  mutable std::mutex mutex_;
  std::condition_variable wake_;
  std::deque<mapping::PlacedRay> queue_;
  std::optional<mapping::GeoAnchor> pending_anchor_;
  bool stopping_ = false;
  MapWorkerStats stats_;                  // guarded by mutex_
  mapping::DelayWindow ping_to_visible_;  // guarded by mutex_

  // The writer's own (only its thread touches them after start()).
  std::optional<mapping::MapBuilder> builder_;
  std::uint64_t saved_version_ = 0;  // the map version in the file on disk
  std::chrono::steady_clock::time_point last_cell_count_{};
  PublishPolicy publishing_{config_.publish_interval};

  mapping::SnapshotSlot<mapping::MapSnapshot> slot_;
  std::thread thread_;
};

}  // namespace cavemap::daemon
