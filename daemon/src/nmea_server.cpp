#include "nmea_server.hpp"

#include <array>

#include <fmt/format.h>
#include <boost/asio/write.hpp>

#include "cavemap/drivers/tcp_listen.hpp"
#include "cavemap/protocol/common/log.hpp"
#include "cavemap/protocol/common/write_queue.hpp"

namespace cavemap::daemon {
namespace {

namespace ip = boost::asio::ip;
constexpr auto kListenRetry = std::chrono::seconds(3);
constexpr int kSendBufferBytes = 16 * 1024;

}  // namespace

struct NmeaServer::Client {
  Client(ip::tcp::socket s, std::uint64_t i, std::size_t max_queue_bytes)
      : socket(std::move(s)), id(i), queue(max_queue_bytes) {
    boost::system::error_code ec;
    const auto ep = socket.remote_endpoint(ec);
    peer = ec ? std::string("?") : fmt::format("{}:{}", ep.address().to_string(), ep.port());
  }
  ip::tcp::socket socket;
  std::uint64_t id;
  std::string peer;
  protocol::WriteQueue<std::string> queue;
  bool open = true;
  std::array<char, 512> discard{};
};

NmeaServer::NmeaServer(boost::asio::io_context& io, const NmeaOutputConfig& config)
    : config_(config), log_(log::get("nmea")), acceptor_(io), retry_timer_(io) {}

NmeaServer::~NmeaServer() {
  stop();
}

bool NmeaServer::allowed(const ip::address& address) const {
  return address_allowed(config_, address);
}

void NmeaServer::start() {
  running_ = true;
  try_listen();
}

void NmeaServer::try_listen() {
  if (!running_) return;
  if (const auto ec = drivers::listen_tcp(acceptor_, config_.bind, config_.port)) {
    const std::string msg =
        fmt::format("cannot listen on {}:{}: {}", config_.bind, config_.port, ec.message());
    if (msg != last_listen_error_) {
      log_->error("{}; retrying every {} s", msg, kListenRetry.count());
    }
    last_listen_error_ = msg;
    retry_timer_.expires_after(kListenRetry);
    retry_timer_.async_wait([this](boost::system::error_code e) {
      if (!e) try_listen();
    });
    return;
  }
  bound_port_ = acceptor_.local_endpoint().port();
  log_->info("serving NMEA 0183 on {}:{}", config_.bind, bound_port_);
  accept_next();
}

void NmeaServer::accept_next() {
  acceptor_.async_accept([this](boost::system::error_code ec, ip::tcp::socket socket) {
    if (!running_) return;
    if (ec) {
      if (ec != boost::asio::error::operation_aborted) {
        log_->warn("accept failed: {}", ec.message());
        accept_next();
      }
      return;
    }
    auto c = std::make_shared<Client>(std::move(socket), next_id_++, config_.max_queue_bytes);
    boost::system::error_code peer_ec;
    const auto ep = c->socket.remote_endpoint(peer_ec);
    if (peer_ec || !allowed(ep.address())) {
      ++refused_;
      log_->warn("refusing {}: not in nmea.allow_from", c->peer);
      boost::system::error_code ignored;
      c->socket.close(ignored);
    } else if (clients_.size() >= config_.max_clients) {
      ++refused_;
      log_->warn("refusing {}: {} clients already connected", c->peer, clients_.size());
      boost::system::error_code ignored;
      c->socket.close(ignored);
    } else {
      ++accepted_;
      // A few kilobytes of kernel buffer is minutes of sentences: a client that stops reading
      // then shows in the bounded queue soon, not after megabytes the kernel would hold.
      boost::system::error_code ignored;
      c->socket.set_option(boost::asio::socket_base::send_buffer_size(kSendBufferBytes), ignored);
      log_->info("client {} connected", c->peer);
      clients_[c->id] = c;
      read_more(c);
    }
    accept_next();
  });
}

void NmeaServer::read_more(const std::shared_ptr<Client>& c) {
  // Read only to notice the client going away; what it says is not listened to.
  c->socket.async_read_some(
      boost::asio::buffer(c->discard), [this, c](boost::system::error_code ec, std::size_t n) {
        if (!c->open) return;
        if (ec) {
          drop(c, ec == boost::asio::error::eof ? "disconnected" : ec.message());
          return;
        }
        bytes_ignored_ += n;
        read_more(c);
      });
}

void NmeaServer::broadcast(const std::string& text) {
  // Copy first: dropping a client erases it from the map.
  std::vector<std::shared_ptr<Client>> all;
  all.reserve(clients_.size());
  for (auto& [id, c] : clients_) all.push_back(c);
  for (auto& c : all) {
    if (!c->open) continue;
    if (!c->queue.push(text, text.size())) {
      ++dropped_slow_;
      log_->warn("dropping client {}: {} bytes queued, it is not reading", c->peer,
                 c->queue.bytes());
      drop(c, "too slow");
      continue;
    }
    write_next(c);
  }
}

void NmeaServer::write_next(const std::shared_ptr<Client>& c) {
  if (!c->open) return;
  const std::string* text = c->queue.start_write();
  if (text == nullptr) return;
  boost::asio::async_write(c->socket, boost::asio::buffer(*text),
                           [this, c](boost::system::error_code ec, std::size_t) {
                             if (!c->open) return;
                             if (ec) {
                               drop(c, ec.message());
                               return;
                             }
                             c->queue.written();
                             write_next(c);
                           });
}

void NmeaServer::drop(const std::shared_ptr<Client>& c, std::string_view why) {
  if (!c->open) return;
  c->open = false;
  log_->info("client {} closed: {}", c->peer, why);
  boost::system::error_code ignored;
  c->socket.shutdown(ip::tcp::socket::shutdown_both, ignored);
  c->socket.close(ignored);
  c->queue.clear();
  clients_.erase(c->id);
}

void NmeaServer::stop() {
  if (!running_) return;
  running_ = false;
  retry_timer_.cancel();
  boost::system::error_code ignored;
  acceptor_.close(ignored);
  auto clients = std::move(clients_);
  clients_.clear();
  for (auto& [id, c] : clients) drop(c, "server stopping");
}

nlohmann::json NmeaServer::status() const {
  return {{"bind", config_.bind},
          {"port", bound_port_ != 0 ? nlohmann::json(bound_port_) : nlohmann::json(nullptr)},
          {"clients", clients_.size()},
          {"accepted", accepted_},
          {"refused", refused_},
          {"dropped_slow", dropped_slow_},
          {"bytes_ignored", bytes_ignored_}};
}

}  // namespace cavemap::daemon
