#pragma once
// The JSON-over-TCP API (docs/api.md): one request object per line, replies tagged "class"
// (gpsd's style), a VERSION greeting on connect.
//
// Acquisition never waits for a client: each client has a bounded outgoing queue and is
// dropped, with a log line, when it falls that far behind. Lines are bounded, clients are
// bounded, idle clients time out, and a malformed or unknown request gets an ERROR object while
// the connection stays open.

#include <chrono>
#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <string>

#include <spdlog/logger.h>
#include <boost/asio/io_context.hpp>
#include <boost/asio/ip/tcp.hpp>
#include <boost/asio/steady_timer.hpp>
#include <nlohmann/json.hpp>
#include <tl/expected.hpp>

#include "cavemap/daemon/config.hpp"
#include "cavemap/protocol/common/write_queue.hpp"

namespace cavemap::daemon {

class ApiServer;

class ApiClient : public std::enable_shared_from_this<ApiClient> {
 public:
  ApiClient(ApiServer& server, boost::asio::ip::tcp::socket socket, std::uint64_t id);

  // Queues one reply line. A client whose queue would exceed the bound is dropped.
  void send(const nlohmann::json& message);
  // The same, for a line already rendered (ending in '\n'): the watch hub renders an event
  // once for all its clients.
  void send_line(std::string line);
  void close(std::string_view why);
  // Closes once everything queued so far has been written (e.g. after a final ERROR).
  void close_when_flushed(std::string_view why);
  [[nodiscard]] bool is_open() const { return open_; }
  [[nodiscard]] std::uint64_t id() const { return id_; }
  [[nodiscard]] const std::string& peer() const { return peer_; }
  [[nodiscard]] std::size_t queued_bytes() const { return queue_.bytes(); }
  // A watching client is exempt from the idle timeout (it is listening, not idle).
  void set_watching(bool watching) { watching_ = watching; }
  [[nodiscard]] bool watching() const { return watching_; }

  void start();

 private:
  friend class ApiServer;
  void read_more();
  void handle_bytes(std::size_t n);
  void handle_line(std::string_view line);
  void write_next();
  void arm_idle_timer();

  ApiServer& server_;
  boost::asio::ip::tcp::socket socket_;
  boost::asio::steady_timer idle_timer_;
  std::uint64_t id_;
  std::string peer_;
  bool open_ = true;
  bool watching_ = false;
  bool discarding_ = false;  // inside an over-long line: skip to its newline
  std::string line_;
  std::string close_reason_;                              // set by close_when_flushed()
  std::chrono::steady_clock::time_point last_request_{};  // or the connection, before any
  protocol::WriteQueue<std::string> queue_;
  std::array<char, 4096> buffer_{};
};

class ApiServer {
 public:
  // A command handler replies through client.send(); it must not block.
  using Command = std::function<void(const nlohmann::json& request, ApiClient& client)>;

  ApiServer(boost::asio::io_context& io, ApiConfig config, nlohmann::json greeting);
  ~ApiServer();

  void add_command(std::string name, Command command);
  // Called on the loop when start() begins accepting clients, with the port it got: the
  // configured one, or the kernel's choice when api.port is 0.
  void on_listening(std::function<void(unsigned port)> handler) {
    on_listening_ = std::move(handler);
  }
  // Binds and listens, once: an error (the port taken, an address not this machine's) names
  // what failed. cavemapd exits on it rather than run unreachable (docs/api.md).
  [[nodiscard]] tl::expected<void, std::string> listen();
  // Accepts clients (listening first if listen() was not called; a failure is logged).
  void start();
  void stop();

  [[nodiscard]] std::size_t client_count() const { return clients_.size(); }
  [[nodiscard]] std::uint16_t bound_port() const { return bound_port_; }
  [[nodiscard]] std::uint64_t dropped_clients() const { return dropped_clients_; }
  [[nodiscard]] std::uint64_t evicted_clients() const { return evicted_clients_; }
  void for_each_client(const std::function<void(ApiClient&)>& fn);

  [[nodiscard]] static nlohmann::json error(std::string_view message);

 private:
  friend class ApiClient;
  void accept_next();
  [[nodiscard]] std::size_t open_clients() const;
  // Closes the longest-idle client that is not watching, for a new one; false if none is.
  bool make_room();
  void dispatch(ApiClient& client, std::string_view line);
  void forget(std::uint64_t id);

  ApiConfig config_;
  nlohmann::json greeting_;
  std::shared_ptr<spdlog::logger> log_;
  boost::asio::ip::tcp::acceptor acceptor_;
  std::map<std::string, Command, std::less<>> commands_;
  std::map<std::uint64_t, std::shared_ptr<ApiClient>> clients_;
  std::uint64_t next_id_ = 1;
  std::uint16_t bound_port_ = 0;
  std::uint64_t dropped_clients_ = 0;
  std::uint64_t evicted_clients_ = 0;
  bool running_ = false;
  std::function<void(unsigned)> on_listening_;
};

}  // namespace cavemap::daemon
