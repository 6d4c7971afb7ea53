#pragma once
// The viewer server's insides, shared by its two WebSocket protocols (private to viewer/src).

#include <chrono>
#include <cstdint>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <spdlog/logger.h>
#include <boost/asio/steady_timer.hpp>
#include <nlohmann/json.hpp>

#include "cavemap/mapping/map_slice.hpp"
#include "cavemap/mapping/work_thread.hpp"
#include "cavemap/viewer/http_server.hpp"
#include "cavemap/viewer/page_frames.hpp"
#include "cavemap/viewer/viewer_server.hpp"

namespace cavemap::viewer {

using Clock = std::chrono::steady_clock;
using SnapshotPtr = std::shared_ptr<const mapping::MapSnapshot>;

// Below this many bytes waiting for a peer, the next map frame is prepared; above it, the
// frame waits until the queue drains (one large frame at a time, never a backlog).
inline constexpr std::size_t kMapBacklogBytes = 256 * 1024;
// Above this, live updates (pose, beams, status) skip a tick: the next one carries the latest.
inline constexpr std::size_t kLiveBacklogBytes = 1 << 20;

// Work-thread only: the known-cell box of the latest snapshot sliced, for choosing a factor.
struct SliceCache {
  std::uint64_t lineage = 0, version = 0;
  bool valid = false;
  std::optional<mapping::KeyBox> box;
  const std::optional<mapping::KeyBox>& get(const mapping::MapSnapshot& snap);
};

struct ViewerCounters {
  std::uint64_t pages_opened = 0, foxglove_opened = 0;
  std::uint64_t map_frames = 0, map_frame_bytes = 0, map_cells_sent = 0;
  std::uint64_t slices = 0, live_messages = 0, live_skipped = 0;
  std::uint64_t foxglove_messages = 0, foxglove_bytes = 0, bad_client_messages = 0;
  std::uint64_t auth_failures = 0;
};

class PageSession;
class FoxgloveSession;

struct ViewerServer::State {
  State(boost::asio::io_context& io, HttpConfig config, ViewerSources sources,
        const LiveModel& live);

  UpgradeDecision decide(const UpgradeRequest& request);
  void arm_tick();
  void tick();

  boost::asio::io_context& io;
  HttpConfig config;
  ViewerSources sources;
  const LiveModel& live;
  std::shared_ptr<spdlog::logger> log;
  mapping::WorkThread work{64, "viewer"};
  SliceCache slice_cache;  // work thread only
  std::unique_ptr<HttpServer> http;
  boost::asio::steady_timer timer;
  bool running = false;
  Clock::time_point last_status{}, last_cloud_tick{};
  std::vector<std::weak_ptr<PageSession>> pages;
  std::vector<std::weak_ptr<FoxgloveSession>> foxglove;
  ViewerCounters counters;
};

class PageSession final : public WsHandler, public std::enable_shared_from_this<PageSession> {
 public:
  PageSession(ViewerServer::State& state, std::weak_ptr<WsPeer> peer, bool authed);

  void on_open() override;
  void on_text(std::string_view message) override;
  void on_binary(std::string_view message) override;
  void on_drained() override;

  void push_live();
  void push_status(const std::shared_ptr<const std::string>& text);
  void pump_map();
  [[nodiscard]] bool authed() const { return authed_; }

 private:
  struct Mirror {
    std::uint64_t lineage = 0;
    std::uint64_t version = 0;  // every brick written up to here has been sent
    bool fresh = true;          // nothing sent yet
    bool in_round = false;      // pages of one round are under way
    bool reset = false;         // the round's first page drops what the page holds
    std::uint64_t round_since = 0, round_version = 0;
    std::optional<mapping::BrickKey> cursor;
    bool busy = false;  // a page is being encoded
    Clock::time_point last_round{};
  };
  struct SliceAsk {
    mapping::SliceAxis axis = mapping::SliceAxis::z;
    double position_m = 0;
    std::int64_t id = 0;
  };

  void welcome();
  void pump_layer(Mirror& m, const ViewerSources::SnapshotFn& source, Layer layer);
  void on_page(Layer layer, BrickPage page);
  void pump_slice();
  void error(std::string_view message);
  bool send(const nlohmann::json& message);

  ViewerServer::State& state_;
  std::weak_ptr<WsPeer> peer_;
  bool authed_;
  int auth_failures_ = 0;
  Mirror measured_, fill_;
  std::optional<SliceAsk> wanted_slice_;
  bool slice_busy_ = false;
  std::uint64_t pose_cursor_ = 0, beam_cursor_ = 0, fix_cursor_ = 0;
  std::uint64_t track_generation_ = 0;
  std::size_t track_sent_ = 0;
};

class FoxgloveSession final : public WsHandler,
                              public std::enable_shared_from_this<FoxgloveSession> {
 public:
  FoxgloveSession(ViewerServer::State& state, std::weak_ptr<WsPeer> peer, std::string protocol);

  void on_open() override;
  void on_text(std::string_view message) override;
  void on_binary(std::string_view message) override;
  void on_drained() override;

  void push_live();
  void pump_map();
  [[nodiscard]] std::size_t subscriptions() const { return subscriptions_.size(); }

 private:
  void status(int level, std::string_view message);
  void subscribe(const nlohmann::json& request);
  void unsubscribe(const nlohmann::json& request);
  // The subscription on a channel (by its index in foxglove::topics()), if any.
  [[nodiscard]] std::optional<std::uint32_t> subscription_of(std::size_t channel) const;
  bool send_message(std::size_t channel, std::int64_t utc_ns, std::string_view payload);

  ViewerServer::State& state_;
  std::weak_ptr<WsPeer> peer_;
  std::string protocol_;
  std::map<std::uint32_t, std::size_t> subscriptions_;  // subscription id -> channel index
  // What each subscription has had: the map version of its last cloud or grid, live cursors.
  std::map<std::size_t, std::uint64_t> map_version_sent_;
  std::uint64_t map_lineage_sent_ = 0;
  bool map_busy_ = false;
  Clock::time_point last_map_{};
  std::size_t last_cloud_bytes_ = 0;
  std::uint64_t pose_cursor_ = 0, beam_cursor_ = 0, fix_cursor_ = 0;
  std::uint64_t track_generation_ = 0;
  std::size_t track_size_ = 0;
  Clock::time_point last_track_{};
};

}  // namespace cavemap::viewer
