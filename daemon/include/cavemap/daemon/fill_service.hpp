#pragma once
// The API's `fill` request (docs/api.md, docs/fill.md): wall filling on a snapshot of the live
// map, off the event-loop thread.
//
// - The request takes the latest published snapshot (O(1); the map worker goes on writing) and
//   fills it on a thread of its own with map.fill's parameters, or with the request's "params"
//   over them. One fill at a time: a second request while one runs gets an ERROR.
// - The fill layer (only the filled cells; the measured map is never touched) is written to
//   state_dir/fill-<UTC time, ms>-v<map version>.cvm, atomically; the reply names the file (a
//   client never chooses a path). The newest map.fill.keep_files such files are kept.
// - The reply, FILL, goes to the client that asked, if it is still connected, from the loop.

#include <atomic>
#include <filesystem>
#include <functional>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>

#include <spdlog/logger.h>
#include <nlohmann/json.hpp>

#include "cavemap/daemon/component.hpp"
#include "cavemap/mapping/map_config.hpp"
#include "cavemap/mapping/octree_map.hpp"

namespace cavemap::daemon {

class ApiConnection;

class FillService final : public Component {
 public:
  using SnapshotSource = std::function<std::shared_ptr<const mapping::MapSnapshot>()>;

  // `source` gives the latest published map (the map worker's snapshot()).
  FillService(AppContext& context, mapping::MapConfig config, SnapshotSource source);
  ~FillService() override;
  FillService(const FillService&) = delete;
  FillService& operator=(const FillService&) = delete;

  [[nodiscard]] std::string_view name() const override { return "fill"; }
  // Registers the API request.
  void start() override;
  // Cancels a running fill (between layers) and joins its thread.
  void stop() override;
  [[nodiscard]] std::optional<nlohmann::json> status() const override;

  // The request handler (event-loop thread); public for tests.
  void handle(const nlohmann::json& request, ApiConnection& client);
  [[nodiscard]] bool running() const { return running_.load(); }
  // Whether stop() has asked a running fill to end (it ends before its next layer).
  [[nodiscard]] bool cancelling() const { return cancel_.load(); }
  // Called on the filling thread after each layer with the fraction done, for tests that
  // need a fill caught in the middle. Event-loop thread, before the request it should see.
  void set_progress_observer(std::function<void(double)> observer) {
    progress_observer_ = std::move(observer);
  }
  // The fill layer of the last successful fill (the viewer shows it), null before one. Any thread.
  [[nodiscard]] std::shared_ptr<const mapping::MapSnapshot> last_layer() const;

 private:
  struct Outcome {
    nlohmann::json reply;  // FILL or ERROR
    std::string file;      // written, or empty
    std::string error;
  };
  [[nodiscard]] Outcome run(const mapping::MapSnapshot& snapshot, const mapping::FillParams& p,
                            const std::function<void(double)>& observer);
  [[nodiscard]] std::filesystem::path fresh_name(std::uint64_t version) const;
  void prune();

  AppContext& context_;
  mapping::MapConfig config_;
  SnapshotSource source_;
  std::shared_ptr<spdlog::logger> log_;
  // Outlives this component in handlers still queued on the loop; false once stopped.
  std::shared_ptr<std::atomic<bool>> alive_ = std::make_shared<std::atomic<bool>>(true);
  std::atomic<bool> running_{false};
  std::atomic<bool> cancel_{false};
  std::function<void(double)> progress_observer_;
  std::thread thread_;

  mutable std::mutex mutex_;  // guards the figures below (STATUS reads them on the loop)
  std::uint64_t runs_ = 0, failures_ = 0;
  std::string last_file_, last_error_;
  nlohmann::json last_stats_;
  std::shared_ptr<const mapping::MapSnapshot> last_layer_;
};

}  // namespace cavemap::daemon
