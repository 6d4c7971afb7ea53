#pragma once
// The live 3-D viewer (docs/viewer.md): the page served over HTTP, its WebSocket feed, and a
// Foxglove WebSocket server on the same port, for cavemapd (live) and `cavemap view` (a map file).
//
// - The page gets the map once as packed binary bricks, then only the bricks the map's change
//   feed says changed, at most every update_interval; one frame in flight per page, so a slow
//   browser gets larger, later deltas instead of a growing queue (and is dropped when a write
//   stalls or its queue passes its bound). Pose, track, beams and GPS come at 10 Hz at most, the
//   device panel's status once a second, a slice when the page asks for one.
// - Foxglove clients (Lichtblick) see foxglove.PointCloud, Grid, SceneUpdate and LocationFix
//   channels in JSON encoding (foxglove_messages.hpp).
// - Map work runs on the viewer's own thread over copy-on-write snapshots: the event loop never
//   traverses the map, and the map's writer never waits for a viewer.
//
// Everything but the sources' `map` and `fill` functions is called on the event-loop thread.

#include <cstdint>
#include <functional>
#include <memory>

#include <boost/asio/io_context.hpp>
#include <nlohmann/json.hpp>

#include "cavemap/mapping/octree_map.hpp"
#include "cavemap/viewer/http_config.hpp"
#include "cavemap/viewer/live_model.hpp"

namespace cavemap::viewer {

struct ViewerSources {
  using SnapshotFn = std::function<std::shared_ptr<const mapping::MapSnapshot>()>;
  SnapshotFn map;   // any thread; null until there is a map
  SnapshotFn fill;  // the wall-fill layer, if any (may be empty)
  // The page's device panel: a STATUS object as the JSON API gives it (devices, log, pose, map).
  std::function<nlohmann::json()> status;
  // Merged into the page's hello: "release", "mode" ("live" or "file"), "source", ...
  nlohmann::json info = nlohmann::json::object();
  double beam_width_deg = 3.0;  // the sonar's in-plane beam width, for the drawn fan
};

class ViewerServer {
 public:
  ViewerServer(boost::asio::io_context& io, HttpConfig config, ViewerSources sources,
               const LiveModel& live);
  ~ViewerServer();
  ViewerServer(const ViewerServer&) = delete;
  ViewerServer& operator=(const ViewerServer&) = delete;

  void start();
  // Closes every connection at once and joins the map thread (its jobs are bounded).
  void stop();

  [[nodiscard]] std::uint16_t port() const;
  // Open HTTP and WebSocket connections, pages and Foxglove clients alike.
  [[nodiscard]] std::size_t connections() const;
  // The viewer's figures for STATUS: connections, pages, Foxglove clients, bytes, drops.
  [[nodiscard]] nlohmann::json status() const;

  struct State;

 private:
  std::unique_ptr<State> state_;
};

// The token check of every viewer connection: equal length and content, in constant time.
[[nodiscard]] bool token_matches(std::string_view given, std::string_view expected);

}  // namespace cavemap::viewer
