#pragma once
// Live event streams for API clients (`{"cmd":"watch",...}`, docs/api.md).
//
// Producers publish events to named streams ("device", "ping", "telemetry", "position",
// "pose", "map"); the hub renders each event once and queues it for every client watching that
// stream, no faster than the rate that client asked for (capped by the stream's maximum).
// Events over a client's rate are skipped, never queued: a slow stream cannot grow a queue,
// and a client that does not read at all is dropped by its bounded queue (ApiConnection::send).

#include <cstdint>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <string_view>

#include <nlohmann/json.hpp>

#include "cavemap/daemon/api_server.hpp"

namespace cavemap::daemon {

class WatchHub {
 public:
  explicit WatchHub(ApiServer& api);

  // A stream clients may watch. max_rate_hz = 0: every event (for rare, important ones).
  void add_stream(std::string name, double max_rate_hz, double default_rate_hz,
                  std::string description);
  // True if some client watches `stream`: producers skip building events nobody wants.
  [[nodiscard]] bool watched(std::string_view stream) const;
  // `event` must carry "class". `steady_ns` is the event's time for rate limiting.
  void publish(std::string_view stream, const nlohmann::json& event, std::int64_t steady_ns);

  [[nodiscard]] std::uint64_t events_published() const { return published_; }
  [[nodiscard]] std::uint64_t events_skipped() const { return skipped_; }
  [[nodiscard]] std::size_t watchers() const;

 private:
  struct Stream {
    double max_rate_hz = 0;
    double default_rate_hz = 0;
    std::string description;
  };
  struct Subscription {
    std::int64_t min_interval_ns = 0;          // 0 = every event
    std::optional<std::int64_t> last_sent_ns;  // none yet: the first event always goes
  };
  struct Watcher {
    std::weak_ptr<ApiConnection> client;
    std::map<std::string, Subscription, std::less<>> streams;
  };

  void handle_watch(const nlohmann::json& request, ApiConnection& client);
  void prune();

  std::map<std::string, Stream, std::less<>> streams_;
  std::map<std::uint64_t, Watcher> watchers_;  // by client id
  std::uint64_t published_ = 0;
  std::uint64_t skipped_ = 0;
};

}  // namespace cavemap::daemon
