#pragma once
// The viewer's HTTP and WebSocket server, on Boost.Beast (docs/viewer.md): GET and HEAD of the
// page's files, and WebSocket upgrades handed to a protocol chosen by the caller.
//
// One event-loop thread owns every connection. Every limit is explicit: connections (over the
// limit: 503), request header size (431), request target length (414), no request bodies (413),
// an idle HTTP connection is closed, a WebSocket message from a client is at most 64 KiB, a
// WebSocket whose queue passes max_queue_bytes or whose write does not finish within
// write_timeout is dropped. Stopping closes every connection at once: it never waits on one.
// Beast stays inside http_server.cpp (it is heavy to compile).

#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include <boost/asio/io_context.hpp>

#include "cavemap/viewer/http_config.hpp"
#include "cavemap/viewer/web_files.hpp"
#include "cavemap/viewer/ws_peer.hpp"

namespace cavemap::viewer {

struct UpgradeRequest {
  std::string_view target;                // "/ws", "/?token=..."
  std::vector<std::string> subprotocols;  // Sec-WebSocket-Protocol, in the client's order
  std::string_view remote;
};

struct UpgradeDecision {
  int refuse_status = 0;  // non-zero: answer with this HTTP status and `refuse_reason`
  std::string refuse_reason;
  std::string subprotocol;  // the one chosen (empty: none)
  std::function<std::shared_ptr<WsHandler>(std::weak_ptr<WsPeer>)> make_handler;
};

struct HttpCounters {
  std::uint64_t requests = 0;
  std::uint64_t refused = 0;       // over the connection limit
  std::uint64_t bad_requests = 0;  // 4xx answers
  std::uint64_t websockets = 0;    // upgrades accepted
  std::uint64_t dropped_slow = 0;  // WebSockets dropped: queue full or a write timed out
  std::uint64_t bytes_sent = 0;    // WebSocket payload bytes written
};

class HttpServer {
 public:
  using UpgradeFn = std::function<UpgradeDecision(const UpgradeRequest&)>;

  HttpServer(boost::asio::io_context& io, HttpConfig config, WebFiles files, UpgradeFn upgrade);
  ~HttpServer();
  HttpServer(const HttpServer&) = delete;
  HttpServer& operator=(const HttpServer&) = delete;

  // Binds and listens; a taken port is logged and retried every few seconds.
  void start();
  void stop();

  [[nodiscard]] std::uint16_t bound_port() const;
  [[nodiscard]] std::size_t connections() const;
  [[nodiscard]] const HttpCounters& counters() const;

  struct Impl;

 private:
  std::unique_ptr<Impl> impl_;
};

}  // namespace cavemap::viewer
