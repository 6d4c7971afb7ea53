#pragma once
// The NMEA output's TCP side: clients connect and read sentences; what they send is read and
// thrown away (bounded by the read buffer, never parsed), so the port is no way in. Clients are
// bounded in number; one that stops reading is dropped once `max_queue_bytes` wait for it, and
// shutdown never waits on a client. Outside loopback, only the configured networks connect.

#include <cstdint>
#include <map>
#include <memory>
#include <string>

#include <spdlog/logger.h>
#include <boost/asio/io_context.hpp>
#include <boost/asio/ip/tcp.hpp>
#include <boost/asio/steady_timer.hpp>
#include <nlohmann/json.hpp>

#include "cavemap/daemon/nmea_output_config.hpp"

namespace cavemap::daemon {

class NmeaServer {
 public:
  NmeaServer(boost::asio::io_context& io, const NmeaOutputConfig& config);
  ~NmeaServer();
  NmeaServer(const NmeaServer&) = delete;
  NmeaServer& operator=(const NmeaServer&) = delete;

  // Binds and listens; if that fails, logs and retries every few seconds.
  void start();
  void stop();
  // Queues the text for every client.
  void broadcast(const std::string& text);

  [[nodiscard]] std::uint16_t port() const { return bound_port_; }
  [[nodiscard]] nlohmann::json status() const;
  // Whether `address` may connect (loopback always; else the allowed networks).
  [[nodiscard]] bool allowed(const boost::asio::ip::address& address) const;

 private:
  struct Client;
  void try_listen();
  void accept_next();
  void read_more(const std::shared_ptr<Client>& c);
  void write_next(const std::shared_ptr<Client>& c);
  void drop(const std::shared_ptr<Client>& c, std::string_view why);

  const NmeaOutputConfig& config_;
  std::shared_ptr<spdlog::logger> log_;
  boost::asio::ip::tcp::acceptor acceptor_;
  boost::asio::steady_timer retry_timer_;
  std::map<std::uint64_t, std::shared_ptr<Client>> clients_;
  std::uint64_t next_id_ = 1;
  std::uint16_t bound_port_ = 0;
  std::uint64_t accepted_ = 0;
  std::uint64_t refused_ = 0;        // not an allowed address, or too many clients
  std::uint64_t dropped_slow_ = 0;   // stopped reading
  std::uint64_t bytes_ignored_ = 0;  // what clients sent
  std::string last_listen_error_;
  bool running_ = false;
};

}  // namespace cavemap::daemon
