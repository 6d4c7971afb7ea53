#include "cavemap/daemon/api_server.hpp"

#include <algorithm>

#include <fmt/format.h>
#include <boost/asio/write.hpp>

#include "cavemap/drivers/tcp_listen.hpp"
#include "cavemap/protocol/api/request.hpp"
#include "cavemap/protocol/common/log.hpp"

namespace cavemap::daemon {
// ApiConnection -------------------------------------------------------------------------------

ApiConnection::ApiConnection(ApiServer& server, boost::asio::ip::tcp::socket socket,
                             std::uint64_t id)
    : server_(server),
      socket_(std::move(socket)),
      idle_timer_(socket_.get_executor()),
      id_(id),
      queue_(server.config_.max_queue_bytes) {
  boost::system::error_code ec;
  const auto ep = socket_.remote_endpoint(ec);
  peer_ = ec ? std::string("?") : fmt::format("{}:{}", ep.address().to_string(), ep.port());
}

void ApiConnection::start() {
  last_request_ = std::chrono::steady_clock::now();
  arm_idle_timer();
  read_more();
}

void ApiConnection::read_more() {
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

void ApiConnection::handle_bytes(std::size_t n) {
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

void ApiConnection::handle_line(std::string_view line) {
  if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
  if (line.find_first_not_of(" \t") == std::string_view::npos) return;  // blank line
  last_request_ = std::chrono::steady_clock::now();
  arm_idle_timer();
  server_.dispatch(*this, line);
}

void ApiConnection::send(const nlohmann::json& message) {
  if (!open_) return;
  std::string line = message.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace);
  line.push_back('\n');
  send_line(std::move(line));
}

void ApiConnection::send_line(std::string line) {
  if (!open_) return;
  const std::size_t n = line.size();
  if (!queue_.push(std::move(line), n)) {
    server_.log_->warn("dropping client {} ({}): {} bytes queued, it is not reading", id_, peer_,
                       queue_.bytes());
    ++server_.dropped_clients_;
    close("too slow");
    return;
  }
  write_next();
}

void ApiConnection::close_when_flushed(std::string_view why) {
  close_reason_ = std::string(why);
  if (queue_.empty()) close(close_reason_);
}

void ApiConnection::write_next() {
  if (!open_ || queue_.writing()) return;
  const std::string* line = queue_.start_write();
  if (line == nullptr) {  // all written
    if (!close_reason_.empty()) close(close_reason_);
    return;
  }
  boost::asio::async_write(socket_, boost::asio::buffer(*line),
                           [self = shared_from_this()](boost::system::error_code ec, std::size_t) {
                             if (!self->open_) return;
                             if (ec) {
                               self->close(ec.message());
                               return;
                             }
                             self->queue_.written();
                             self->write_next();
                           });
}

void ApiConnection::arm_idle_timer() {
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

void ApiConnection::close(std::string_view why) {
  if (!open_) return;
  open_ = false;
  server_.log_->debug("client {} ({}) closed: {}", id_, peer_, why);
  boost::system::error_code ignored;
  idle_timer_.cancel();
  socket_.shutdown(boost::asio::ip::tcp::socket::shutdown_both, ignored);
  socket_.close(ignored);
  queue_.clear();
  server_.forget(id_);
}

// ApiServer -----------------------------------------------------------------------------------

ApiServer::ApiServer(boost::asio::io_context& io, ApiConfig config, nlohmann::json greeting)
    : config_(std::move(config)),
      greeting_(std::move(greeting)),
      log_(log::get("api")),
      acceptor_(io) {}

ApiServer::~ApiServer() {
  stop();
}

nlohmann::json ApiServer::error(std::string_view message) {
  return {{"class", "ERROR"}, {"message", message}};
}

void ApiServer::add_command(std::string name, Command command) {
  commands_[std::move(name)] = std::move(command);
}

tl::expected<void, std::string> ApiServer::listen() {
  if (acceptor_.is_open()) return {};
  if (const auto ec = drivers::listen_tcp(acceptor_, config_.bind, config_.port)) {
    return tl::unexpected(
        fmt::format("cannot listen on {}:{}: {}{}", config_.bind, config_.port, ec.message(),
                    ec == boost::asio::error::address_in_use
                        ? " (another cavemapd on this port? one daemon per set of devices)"
                        : ""));
  }
  bound_port_ = acceptor_.local_endpoint().port();
  log_->info("listening on {}:{}", config_.bind, bound_port_);
  return {};
}

void ApiServer::start() {
  if (running_) return;
  if (auto l = listen(); !l) {
    log_->error("{}", l.error());
    return;
  }
  running_ = true;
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
    auto client = std::make_shared<ApiConnection>(*this, std::move(socket), next_id_++);
    if (open_clients() >= config_.max_clients && !make_room()) {
      log_->warn("refusing client {}: {} clients connected, every one watching", client->peer(),
                 open_clients());
      clients_[client->id()] = client;
      client->send(error(fmt::format(
          "too many clients (limit {}, api.max_clients), and every one is watching a stream",
          config_.max_clients)));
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

std::size_t ApiServer::open_clients() const {
  // Clients being closed (an ERROR still flushing) hold no slot.
  return static_cast<std::size_t>(std::count_if(
      clients_.begin(), clients_.end(),
      [](const auto& c) { return c.second->is_open() && c.second->close_reason_.empty(); }));
}

bool ApiServer::make_room() {
  // A full server never locks a new client out: the connection idle longest without a watch
  // (a forgotten terminal, a tab left open) gives up its slot. Watching clients are listening
  // and are not idle.
  std::shared_ptr<ApiConnection> oldest;
  for (const auto& [id, c] : clients_) {
    if (!c->is_open() || c->watching() || !c->close_reason_.empty()) continue;
    if (!oldest || c->last_request_ < oldest->last_request_) oldest = c;
  }
  if (!oldest) return false;
  const double idle_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - oldest->last_request_)
          .count();
  log_->info("closing client {} ({}), idle {:.0f} s, to make room for a new one", oldest->id(),
             oldest->peer(), idle_s);
  ++evicted_clients_;
  oldest->send(error(fmt::format(
      "closed to make room for a new client: the server holds {} connections (api.max_clients) "
      "and this one had been idle longest ({:.0f} s)",
      config_.max_clients, idle_s)));
  oldest->close_when_flushed("evicted: idle longest while the server was full");
  return true;
}

void ApiServer::dispatch(ApiConnection& client, std::string_view line) {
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

void ApiServer::for_each_client(const std::function<void(ApiConnection&)>& fn) {
  // Copy first: fn may drop a client (send() on a full queue), which erases from the map.
  std::vector<std::shared_ptr<ApiConnection>> snapshot;
  snapshot.reserve(clients_.size());
  for (auto& [id, c] : clients_) snapshot.push_back(c);
  for (auto& c : snapshot) {
    if (c->is_open()) fn(*c);
  }
}

void ApiServer::stop() {
  if (!running_) return;
  running_ = false;
  boost::system::error_code ignored;
  acceptor_.close(ignored);
  auto clients = std::move(clients_);
  clients_.clear();
  for (auto& [id, c] : clients) c->close("server stopping");
}

}  // namespace cavemap::daemon
