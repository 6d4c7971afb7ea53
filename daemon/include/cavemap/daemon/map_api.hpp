#pragma once
// The map's part of the API (docs/api.md, "The map"): the requests map_info, slice, changes and
// snapshot, and the `map` watch stream.
//
// - Every request reads the map worker's latest copy-on-write snapshot, so nothing here ever
//   blocks the map's writer, and the writer never waits for a reader.
// - Arguments are checked on the event loop (a bad one is an ERROR at once; a slice's by
//   protocol::api::parse_slice_request); the work itself (slicing, encoding bricks, counting
//   the known extent, writing a map file) runs on this component's own query thread, and the
//   reply is handed back to the loop, so a big slice never delays acquisition or another
//   client's reply. The query queue is bounded: past it a request gets a "busy" ERROR instead
//   of waiting. A slice's work is bounded too (clipped to the map, kMaxSliceCells), and stop()
//   cancels the running one: shutdown never waits on a query.
// - Replies are bounded by the client's queue (api.max_queue_bytes): a slice or a page of
//   changes that could not be queued is refused with an ERROR that says how to ask for less.
// - The `map` stream: a MAP event when a new snapshot is published, at the client's rate.

#include <atomic>
#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <string>

#include <spdlog/logger.h>
#include <boost/asio/steady_timer.hpp>
#include <nlohmann/json.hpp>

#include "cavemap/daemon/component.hpp"
#include "cavemap/mapping/map_slice.hpp"
#include "cavemap/mapping/octree_map.hpp"
#include "cavemap/mapping/work_thread.hpp"

namespace cavemap::daemon {

class ApiConnection;
class MapWorker;

// Limits on what one reply may carry (docs/api.md); the client's queue bound lowers them.
inline constexpr std::uint64_t kMaxSlicePixels = std::uint64_t{1} << 22;  // 2048 × 2048
// Cells one slice may read, whatever its factor.
inline constexpr std::uint64_t kMaxSliceCells = mapping::kMaxServedSliceCells;
inline constexpr std::size_t kDefaultChangesBricks = 1024;
inline constexpr std::size_t kMaxChangesBricks = 4096;
inline constexpr std::size_t kMaxQueuedQueries = 32;
// Per client: one client's burst of big slices must not make everyone else's requests wait.
inline constexpr std::size_t kMaxQueuedQueriesPerClient = 4;

// A reply and, for a slice, its cells as base64 outside the JSON object: nlohmann's dump would
// scan every one of a megabyte of characters for escapes that base64 never needs.
struct MapReply {
  nlohmann::json object;
  std::string cells_base64;  // empty: none
};
// The reply line as sent: the object, with "cells" appended when there are any, and '\n'.
[[nodiscard]] std::string render_reply(const MapReply& reply);

class MapApi final : public Component {
 public:
  // `worker` is null when the map is disabled: the requests then answer with an ERROR saying so.
  MapApi(AppContext& context, MapWorker* worker);
  ~MapApi() override;
  MapApi(const MapApi&) = delete;
  MapApi& operator=(const MapApi&) = delete;

  [[nodiscard]] std::string_view name() const override { return "map_api"; }
  void start() override;
  void stop() override;
  [[nodiscard]] std::optional<nlohmann::json> status() const override;

  // The latest snapshot, or the reason there is none (any thread).
  using SnapshotPtr = std::shared_ptr<const mapping::MapSnapshot>;

 private:
  struct Query {
    std::weak_ptr<ApiConnection> client;
    std::uint64_t client_id = 0;
    std::string command;
    std::function<MapReply()> work;
  };

  void register_commands();
  // Runs `work` on the query thread and sends what it returns to the client, from the loop.
  void enqueue(ApiConnection& client, std::string command, std::function<MapReply()> work);
  void run_query(Query q);
  // One of the client's waiting queries has started or was refused: its count goes down.
  // Caller holds mutex_.
  void release_waiting(std::uint64_t client_id);
  [[nodiscard]] tl::expected<SnapshotPtr, std::string> latest() const;
  // The known cells' extent of a snapshot, cached by (lineage, version). Query thread only.
  const std::optional<mapping::KeyBox>& known_box(const mapping::MapSnapshot& snap);
  // Bytes one reply may take: what the client's queue holds, less room for what else is queued.
  [[nodiscard]] std::size_t reply_budget() const;

  void on_map_info(const nlohmann::json& request, ApiConnection& client);
  void on_slice(const nlohmann::json& request, ApiConnection& client);
  void on_changes(const nlohmann::json& request, ApiConnection& client);
  void on_snapshot(const nlohmann::json& request, ApiConnection& client);
  void poll_for_map_events();

  AppContext& context_;
  MapWorker* worker_;
  std::shared_ptr<spdlog::logger> log_;
  boost::asio::steady_timer poll_timer_;
  std::uint64_t last_event_version_ = 0;
  std::uint64_t last_event_lineage_ = 0;

  // The query thread; stop() raises its cancel flag, which stops the running query.
  mapping::WorkThread queries_{kMaxQueuedQueries, "api"};
  bool started_ = false;
  mutable std::mutex mutex_;
  // Queries waiting (not yet started), per client id; guarded by mutex_.
  std::map<std::uint64_t, std::size_t> waiting_;
  // Counters, guarded by mutex_.
  std::uint64_t served_ = 0;
  std::uint64_t refused_busy_ = 0;
  std::uint64_t snapshots_written_ = 0;
  double last_query_ms_ = 0;
  std::string last_query_;

  // Query thread only.
  std::uint64_t box_lineage_ = 0, box_version_ = 0;
  bool box_valid_ = false;
  std::optional<mapping::KeyBox> box_;
};

}  // namespace cavemap::daemon
