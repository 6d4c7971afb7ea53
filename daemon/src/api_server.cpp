#include "cavemap/daemon/api_server.hpp"

#include <algorithm>

#include <fmt/format.h>
#include <boost/asio/write.hpp>

#include "cavemap/protocol/api/request.hpp"
#include "cavemap/protocol/common/log.hpp"

namespace cavemap::daemon {
namespace {

constexpr auto kListenRetry = std::chrono::seconds(3);

}  // namespace

// ApiClient -----------------------------------------------------------------------------------

ApiClient::ApiClient(ApiServer& server, boost::asio::ip::tcp::socket socket, std::uint64_t id)
    : server_(server), socket_(std::move(socket)), idle_timer_(socket_.get_executor()), id_(id) {
  boost::system::error_code ec;
  const auto ep = socket_.remote_endpoint(ec);
  peer_ = ec ? std::string("?") : fmt::format("{}:{}", ep.address().to_string(), ep.port());
}

void ApiClient::start() {
  arm_idle_timer();
  read_more();
}

void ApiClient::read_more() {
  socket_.async_read_some(
      boost::asio::buffer(buffer_),
      [self = shared_from_this()](boost::system::error_code ec, std::size_t n) {
        if (!self->open_) return;
        if (ec) {
          self->close(ec == boost::asio::error::eof ? "disconnected" : ec.message());
          return;
        }
        self->handle_bytes(n);
        if (self->open_) self->read_more();
      });
}

void ApiClient::handle_bytes(std::size_t n) {
  std::string_view data(buffer_.data(), n);
  while (!data.empty() && open_) {
    const auto nl = data.find('\n');
    const std::string_view piece = data.substr(0, nl);
    if (!discarding_) {
      if (line_.size() + piece.size() > server_.config_.max_line_bytes) {
        send(ApiServer::error(
            fmt::format("request longer than {} bytes refused", server_.config_.max_line_bytes)));
        line_.clear();
        discarding_ = true;
      } else {
        line_.append(piece);
      }
    }
    if (nl == std::string_view::npos) break;
    if (!discarding_) {
      std::string line = std::move(line_);
      line_.clear();
      handle_line(line);
    }
    discarding_ = false;
    data.remove_prefix(nl + 1);
  }
}

void ApiClient::handle_line(std::string_view line) {
  if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
  if (line.find_first_not_of(" \t") == std::string_view::npos) return;  // blank line
  arm_idle_timer();
  server_.dispatch(*this, line);
}

void ApiClient::send(const nlohmann::json& message) {
  if (!open_) return;
  std::string line = message.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace);
  line.push_back('\n');
  send_line(std::move(line));
}

void ApiClient::send_line(std::string line) {
  if (!open_) return;
  if (queued_bytes_ + line.size() > server_.config_.max_queue_bytes) {
    server_.log_->warn("dropping client {} ({}): {} bytes queued, it is not reading", id_, peer_,
                       queued_bytes_);
    ++server_.dropped_clients_;
    close("too slow");
    return;
  }
  queued_bytes_ += line.size();
  queue_.push_back(std::move(line));
  if (!writing_) write_next();
}

void ApiClient::close_when_flushed(std::string_view why) {
  close_reason_ = std::string(why);
  if (queue_.empty()) close(close_reason_);
}

void ApiClient::write_next() {
  if (queue_.empty() || !open_) {
    writing_ = false;
    if (open_ && !close_reason_.empty()) close(close_reason_);
    return;
  }
  writing_ = true;
  boost::asio::async_write(socket_, boost::asio::buffer(queue_.front()),
                           [self = shared_from_this()](boost::system::error_code ec, std::size_t) {
                             if (!self->open_) return;
                             if (ec) {
                               self->close(ec.message());
                               return;
                             }
                             self->queued_bytes_ -= self->queue_.front().size();
                             self->queue_.pop_front();
                             self->write_next();
                           });
}

void ApiClient::arm_idle_timer() {
  idle_timer_.expires_after(server_.config_.idle_timeout);
  idle_timer_.async_wait([self = shared_from_this()](boost::system::error_code ec) {
    if (ec || !self->open_) return;
    if (self->watching_) {
      self->arm_idle_timer();
      return;
    }
    self->server_.log_->info("closing idle client {} ({})", self->id_, self->peer_);
    self->close("idle");
  });
}

void ApiClient::close(std::string_view why) {
  if (!open_) return;
  open_ = false;
  server_.log_->debug("client {} ({}) closed: {}", id_, peer_, why);
  boost::system::error_code ignored;
  idle_timer_.cancel();
  socket_.shutdown(boost::asio::ip::tcp::socket::shutdown_both, ignored);
  socket_.close(ignored);
  queue_.clear();
  queued_bytes_ = 0;
  server_.forget(id_);
}

// ApiServer -----------------------------------------------------------------------------------

ApiServer::ApiServer(boost::asio::io_context& io, ApiConfig config, nlohmann::json greeting)
    : config_(std::move(config)),
      greeting_(std::move(greeting)),
      log_(log::get("api")),
      acceptor_(io),
      retry_timer_(io) {}

ApiServer::~ApiServer() {
  stop();
}

nlohmann::json ApiServer::error(std::string_view message) {
  return {{"class", "ERROR"}, {"message", message}};
}

void ApiServer::add_command(std::string name, Command command) {
  commands_[std::move(name)] = std::move(command);
}

void ApiServer::start() {
  running_ = true;
  try_listen();
}

void ApiServer::try_listen() {
  if (!running_) return;
  boost::system::error_code ec;
  const boost::asio::ip::tcp::endpoint ep(boost::asio::ip::make_address(config_.bind, ec),
                                          static_cast<std::uint16_t>(config_.port));
  if (!ec) acceptor_.open(ep.protocol(), ec);
  if (!ec) acceptor_.set_option(boost::asio::socket_base::reuse_address(true), ec);
  if (!ec) acceptor_.bind(ep, ec);
  if (!ec) acceptor_.listen(boost::asio::socket_base::max_listen_connections, ec);
  if (ec) {
    boost::system::error_code ignored;
    acceptor_.close(ignored);
    const std::string msg =
        fmt::format("cannot listen on {}:{}: {}", config_.bind, config_.port, ec.message());
    if (msg != last_listen_error_)
      log_->error("{}; retrying every {} s", msg, kListenRetry.count());
    last_listen_error_ = msg;
    retry_timer_.expires_after(kListenRetry);
    retry_timer_.async_wait([this](boost::system::error_code e) {
      if (!e) try_listen();
    });
    return;
  }
  bound_port_ = acceptor_.local_endpoint().port();
  log_->info("listening on {}:{}", config_.bind, bound_port_);
  if (on_listening_) on_listening_(bound_port_);
  accept_next();
}

void ApiServer::accept_next() {
  acceptor_.async_accept([this](boost::system::error_code ec, boost::asio::ip::tcp::socket socket) {
    if (!running_) return;
    if (ec) {
      if (ec != boost::asio::error::operation_aborted) {
        log_->warn("accept failed: {}", ec.message());
        accept_next();
      }
      return;
    }
    auto client = std::make_shared<ApiClient>(*this, std::move(socket), next_id_++);
    if (clients_.size() >= config_.max_clients) {
      log_->warn("refusing client {}: {} clients already connected", client->peer(),
                 clients_.size());
      clients_[client->id()] = client;
      client->send(error(fmt::format("too many clients (limit {})", config_.max_clients)));
      client->close_when_flushed("refused: too many clients");
      accept_next();
      return;
    }
    log_->debug("client {} connected from {}", client->id(), client->peer());
    clients_[client->id()] = client;
    client->send(greeting_);
    client->start();
    accept_next();
  });
}

void ApiServer::dispatch(ApiClient& client, std::string_view line) {
  auto request = protocol::api::parse_request(line, config_.token);
  if (!request) {
    client.send(error(request.error()));
    return;
  }
  const std::string& name = request->cmd;
  const auto it = commands_.find(name);
  if (it == commands_.end()) {
    std::string known;
    for (const auto& [n, _] : commands_) known += (known.empty() ? "" : ", ") + n;
    client.send(error(fmt::format("unknown command \"{}\" (known: {})", name, known)));
    return;
  }
  try {
    it->second(request->body, client);
  } catch (const std::exception& e) {
    // A handler bug must cost one reply, never the daemon.
    log_->error("command \"{}\" failed: {}", name, e.what());
    client.send(error(fmt::format("command \"{}\" failed: {}", name, e.what())));
  }
}

void ApiServer::forget(std::uint64_t id) {
  clients_.erase(id);
}

void ApiServer::for_each_client(const std::function<void(ApiClient&)>& fn) {
  // Copy first: fn may drop a client (send() on a full queue), which erases from the map.
  std::vector<std::shared_ptr<ApiClient>> snapshot;
  snapshot.reserve(clients_.size());
  for (auto& [id, c] : clients_) snapshot.push_back(c);
  for (auto& c : snapshot) {
    if (c->is_open()) fn(*c);
  }
}

void ApiServer::stop() {
  if (!running_) return;
  running_ = false;
  retry_timer_.cancel();
  boost::system::error_code ignored;
  acceptor_.close(ignored);
  auto clients = std::move(clients_);
  clients_.clear();
  for (auto& [id, c] : clients) c->close("server stopping");
}

}  // namespace cavemap::daemon
