#include "cavemap/viewer/http_server.hpp"

#include <map>
#include <optional>

#include <fmt/format.h>
#include <boost/asio/ip/tcp.hpp>
#include <boost/asio/steady_timer.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/http.hpp>
#include <boost/beast/websocket.hpp>

#include "cavemap/drivers/tcp_listen.hpp"
#include "cavemap/protocol/common/log.hpp"
#include "cavemap/protocol/common/write_queue.hpp"

namespace cavemap::viewer {
namespace {

namespace asio = boost::asio;
namespace beast = boost::beast;
namespace http = beast::http;
namespace websocket = beast::websocket;
using tcp = asio::ip::tcp;

constexpr std::size_t kMaxHeaderBytes = 8 * 1024;
constexpr std::size_t kMaxTargetBytes = 2048;
constexpr std::size_t kMaxClientMessageBytes = 64 * 1024;
constexpr auto kListenRetry = std::chrono::seconds(3);
constexpr auto kHandshakeTimeout = std::chrono::seconds(10);
constexpr auto kRefusalTimeout = std::chrono::seconds(5);
// A WebSocket's kernel send buffer: ample for a LAN's bandwidth-delay product, and small enough
// that a browser that stops reading fills it quickly, so write_timeout finds it in seconds
// instead of after the kernel has buffered megabytes for it.
constexpr int kWebSocketSendBuffer = 512 * 1024;

std::string remote_of(const tcp::socket& s) {
  boost::system::error_code ec;
  const auto ep = s.remote_endpoint(ec);
  return ec ? std::string("?") : fmt::format("{}:{}", ep.address().to_string(), ep.port());
}

// Every connection, HTTP or WebSocket, is one of these in the server's registry.
class Connection {
 public:
  virtual ~Connection() = default;
  virtual void shutdown(std::string_view why) = 0;
};

}  // namespace

struct HttpServer::Impl {
  Impl(asio::io_context& io_, HttpConfig config_, WebFiles files_, UpgradeFn upgrade_)
      : io(io_),
        config(std::move(config_)),
        files(std::move(files_)),
        upgrade(std::move(upgrade_)),
        log(log::get("viewer")),
        acceptor(io_),
        retry(io_) {}

  void try_listen();
  void accept_next();
  void forget(std::uint64_t id) { connections.erase(id); }

  asio::io_context& io;
  HttpConfig config;
  WebFiles files;
  UpgradeFn upgrade;
  std::shared_ptr<spdlog::logger> log;
  tcp::acceptor acceptor;
  asio::steady_timer retry;
  std::map<std::uint64_t, std::weak_ptr<Connection>> connections;
  std::uint64_t next_id = 1;
  std::uint16_t port = 0;
  bool running = false;
  HttpCounters counters;
  std::string last_listen_error;
};

namespace {

using Impl = HttpServer::Impl;

class WsSession final : public Connection,
                        public WsPeer,
                        public std::enable_shared_from_this<WsSession> {
 public:
  using Factory = std::function<std::shared_ptr<WsHandler>(std::weak_ptr<WsPeer>)>;

  WsSession(Impl& server, std::uint64_t id, tcp::socket socket, std::string remote,
            std::string subprotocol, Factory factory)
      : server_(server),
        id_(id),
        remote_(std::move(remote)),
        subprotocol_(std::move(subprotocol)),
        factory_(std::move(factory)),
        ws_(std::move(socket)),
        write_timer_(server.io),
        queue_(server.config.max_queue_bytes) {}

  void accept(http::request<http::empty_body> request) {
    beast::get_lowest_layer(ws_).expires_never();  // the websocket's own timeouts from here on
    boost::system::error_code ignored;
    beast::get_lowest_layer(ws_).socket().set_option(
        asio::socket_base::send_buffer_size(kWebSocketSendBuffer), ignored);
    ws_.set_option(
        websocket::stream_base::timeout{kHandshakeTimeout, websocket::stream_base::none(), false});
    ws_.set_option(
        websocket::stream_base::decorator([sub = subprotocol_](websocket::response_type& res) {
          res.set(http::field::server, "cavemap");
          if (!sub.empty()) res.set(http::field::sec_websocket_protocol, sub);
        }));
    ws_.read_message_max(kMaxClientMessageBytes);
    ws_.async_accept(request, [self = shared_from_this()](beast::error_code ec) {
      if (!self->open_) return;
      if (ec) return self->close(fmt::format("handshake failed: {}", ec.message()));
      ++self->server_.counters.websockets;
      self->handler_ = self->factory_(std::weak_ptr<WsPeer>(self));
      self->factory_ = nullptr;
      if (self->handler_) self->handler_->on_open();
      if (self->open_) self->read_next();
    });
  }

  // WsPeer
  [[nodiscard]] std::uint64_t id() const override { return id_; }
  [[nodiscard]] const std::string& remote() const override { return remote_; }
  bool send_text(std::string text) override {
    return enqueue(std::make_shared<const std::string>(std::move(text)), false);
  }
  bool send_binary(std::shared_ptr<const std::string> bytes) override {
    return enqueue(std::move(bytes), true);
  }
  [[nodiscard]] std::size_t queued_bytes() const override { return queue_.bytes(); }
  [[nodiscard]] bool is_open() const override { return open_; }
  void close(std::string_view why) override {
    if (!open_) return;
    open_ = false;
    server_.log->debug("websocket {} ({}) closed: {}", id_, remote_, why);
    write_timer_.cancel();
    queue_.clear();
    if (auto h = std::move(handler_)) h->on_close();
    beast::error_code ignored;
    auto& socket = beast::get_lowest_layer(ws_).socket();
    socket.shutdown(tcp::socket::shutdown_both, ignored);
    socket.close(ignored);
    server_.forget(id_);
  }
  void close_when_flushed(std::string_view why) override {
    close_reason_ = std::string(why);
    if (!queue_.writing()) close(close_reason_);
  }
  void shutdown(std::string_view why) override { close(why); }

 private:
  struct Out {
    std::shared_ptr<const std::string> data;
    bool binary;
  };

  bool enqueue(std::shared_ptr<const std::string> data, bool binary) {
    if (!open_ || !close_reason_.empty()) return false;
    const std::size_t n = data->size();
    if (!queue_.push(Out{std::move(data), binary}, n)) {
      server_.log->warn("dropping websocket {} ({}): {} bytes queued, it is not reading", id_,
                        remote_, queue_.bytes());
      ++server_.counters.dropped_slow;
      close("too slow");
      return false;
    }
    write_next();
    return open_;
  }

  void write_next() {
    if (!open_ || queue_.writing()) return;
    const Out* out = queue_.start_write();
    if (out == nullptr) {  // all written
      if (!close_reason_.empty()) return close(close_reason_);
      if (handler_) handler_->on_drained();
      return;
    }
    ws_.binary(out->binary);
    write_timer_.expires_after(server_.config.write_timeout);
    write_timer_.async_wait([weak = weak_from_this()](boost::system::error_code ec) {
      if (ec) return;
      if (auto self = weak.lock(); self && self->open_) {
        self->server_.log->warn("dropping websocket {} ({}): a write took over {} s", self->id_,
                                self->remote_, self->server_.config.write_timeout.count());
        ++self->server_.counters.dropped_slow;
        self->close("write timed out");
      }
    });
    ws_.async_write(asio::buffer(*out->data),
                    [self = shared_from_this()](beast::error_code ec, std::size_t n) {
                      self->write_timer_.cancel();
                      if (!self->open_) return;
                      if (ec) return self->close(ec.message());
                      self->server_.counters.bytes_sent += n;
                      self->queue_.written();
                      self->write_next();
                    });
  }

  void read_next() {
    ws_.async_read(in_, [self = shared_from_this()](beast::error_code ec, std::size_t) {
      if (!self->open_) return;
      if (ec) {
        return self->close(ec == websocket::error::closed ? "closed by the peer" : ec.message());
      }
      const auto data = self->in_.cdata();
      const std::string_view message(static_cast<const char*>(data.data()), data.size());
      if (self->handler_) {
        if (self->ws_.got_text()) {
          self->handler_->on_text(message);
        } else {
          self->handler_->on_binary(message);
        }
      }
      self->in_.consume(self->in_.size());
      if (self->open_) self->read_next();
    });
  }

  Impl& server_;
  std::uint64_t id_;
  std::string remote_;
  std::string subprotocol_;
  Factory factory_;
  websocket::stream<beast::tcp_stream> ws_;
  asio::steady_timer write_timer_;
  beast::flat_buffer in_;
  std::shared_ptr<WsHandler> handler_;
  protocol::WriteQueue<Out> queue_;
  bool open_ = true;
  std::string close_reason_;
};

class HttpSession final : public Connection, public std::enable_shared_from_this<HttpSession> {
 public:
  HttpSession(Impl& server, std::uint64_t id, tcp::socket socket, bool refuse)
      : server_(server),
        id_(id),
        remote_(remote_of(socket)),
        stream_(std::move(socket)),
        refuse_(refuse) {}

  void start() {
    if (refuse_) {
      ++server_.counters.refused;
      return respond(
          http::status::service_unavailable,
          fmt::format("too many connections (limit {})\n", server_.config.max_connections), true,
          kRefusalTimeout);
    }
    read_next();
  }
  void shutdown(std::string_view) override { finish(); }

 private:
  void read_next() {
    parser_.emplace();
    parser_->header_limit(kMaxHeaderBytes);
    parser_->body_limit(0);
    stream_.expires_after(server_.config.idle_timeout);
    http::async_read(
        stream_, buffer_, *parser_,
        [self = shared_from_this()](beast::error_code ec, std::size_t) { self->on_read(ec); });
  }

  void on_read(beast::error_code ec) {
    if (done_) return;
    if (ec) {
      if (ec == http::error::header_limit) {
        return refuse(http::status::request_header_fields_too_large,
                      "request header larger than 8 KiB\n");
      }
      if (ec == http::error::body_limit || ec == http::error::unexpected_body) {
        return refuse(http::status::payload_too_large, "request bodies are not accepted\n");
      }
      if (ec.category() == http::make_error_code(http::error::bad_method).category() &&
          ec != http::error::end_of_stream && ec != http::error::partial_message) {
        return refuse(http::status::bad_request, fmt::format("bad request: {}\n", ec.message()));
      }
      return finish();  // the peer left, timed out, or closed mid-request
    }
    ++server_.counters.requests;
    const auto& req = parser_->get();
    const std::string_view target(req.target().data(), req.target().size());
    if (target.size() > kMaxTargetBytes) {
      return refuse(http::status::uri_too_long, "request target longer than 2048 bytes\n");
    }
    if (target.empty() || target.front() != '/') {
      return refuse(http::status::bad_request, "the request target must start with /\n");
    }
    if (websocket::is_upgrade(req)) return upgrade(target);
    if (req.method() != http::verb::get && req.method() != http::verb::head) {
      return refuse(http::status::method_not_allowed, "only GET and HEAD are served\n");
    }
    const WebFile* file = server_.files.find(target);
    if (file == nullptr) {
      if (target_path(target) == "/" || target_path(target) == "/index.html") {
        std::string why = "the viewer's page files are missing:\n";
        for (const std::string& m : server_.files.missing()) why += "  " + m + "\n";
        return respond(http::status::service_unavailable, why, false, server_.config.write_timeout);
      }
      ++server_.counters.bad_requests;
      return respond(http::status::not_found, "not found\n", !req.keep_alive(),
                     server_.config.write_timeout);
    }
    auto res = std::make_shared<http::response<http::span_body<const char>>>(http::status::ok,
                                                                             req.version());
    set_common(*res);
    res->set(http::field::content_type,
             beast::string_view(file->content_type.data(), file->content_type.size()));
    res->set(http::field::cache_control, file->cacheable ? "max-age=86400" : "no-cache");
    res->keep_alive(req.keep_alive());
    if (req.method() == http::verb::head) {
      res->content_length(file->body->size());
    } else {
      res->body() = {file->body->data(), file->body->size()};
      res->prepare_payload();
    }
    write(res, file->body, !req.keep_alive(), server_.config.write_timeout);
  }

  void upgrade(std::string_view target) {
    const auto& req = parser_->get();
    UpgradeRequest u{target, {}, remote_};
    const auto protocols = req[http::field::sec_websocket_protocol];
    std::string_view rest(protocols.data(), protocols.size());
    while (!rest.empty()) {
      const auto comma = rest.find(',');
      std::string_view p = rest.substr(0, comma);
      while (!p.empty() && (p.front() == ' ' || p.front() == '\t')) p.remove_prefix(1);
      while (!p.empty() && (p.back() == ' ' || p.back() == '\t')) p.remove_suffix(1);
      if (!p.empty()) u.subprotocols.emplace_back(p);
      if (comma == std::string_view::npos) break;
      rest.remove_prefix(comma + 1);
    }
    UpgradeDecision d = server_.upgrade(u);
    if (d.refuse_status != 0) {
      return refuse(static_cast<http::status>(d.refuse_status), d.refuse_reason + "\n");
    }
    done_ = true;
    stream_.expires_never();
    auto ws = std::make_shared<WsSession>(server_, id_, stream_.release_socket(), remote_,
                                          std::move(d.subprotocol), std::move(d.make_handler));
    server_.connections[id_] = ws;
    ws->accept(parser_->release());
  }

  void refuse(http::status status, std::string text) {
    ++server_.counters.bad_requests;
    respond(status, std::move(text), true, kRefusalTimeout);
  }

  void set_common(http::response_header<>& res) const {
    res.set(http::field::server, "cavemap");
    res.set("X-Content-Type-Options", "nosniff");
    res.set("Content-Security-Policy",
            "default-src 'self'; connect-src 'self' ws: wss:; img-src 'self' data:; "
            "style-src 'self'");
  }

  void respond(http::status status, std::string text, bool close, std::chrono::seconds timeout) {
    auto res = std::make_shared<http::response<http::string_body>>(status, 11);
    set_common(*res);
    res->set(http::field::content_type, "text/plain; charset=utf-8");
    if (status == http::status::method_not_allowed) res->set(http::field::allow, "GET, HEAD");
    res->keep_alive(!close);
    res->body() = std::move(text);
    res->prepare_payload();
    write(res, nullptr, close, timeout);
  }

  template <class Response>
  void write(std::shared_ptr<Response> res, std::shared_ptr<const std::string> keep, bool close,
             std::chrono::seconds timeout) {
    stream_.expires_after(timeout);
    http::async_write(stream_, *res,
                      [self = shared_from_this(), res, keep = std::move(keep), close](
                          beast::error_code ec, std::size_t) {
                        if (self->done_) return;
                        if (ec || close) return self->finish();
                        self->read_next();
                      });
  }

  void finish() {
    if (done_) return;
    done_ = true;
    beast::error_code ignored;
    stream_.socket().shutdown(tcp::socket::shutdown_both, ignored);
    stream_.close();
    server_.forget(id_);
  }

  Impl& server_;
  std::uint64_t id_;
  std::string remote_;
  beast::tcp_stream stream_;
  beast::flat_buffer buffer_;
  std::optional<http::request_parser<http::empty_body>> parser_;
  bool refuse_;
  bool done_ = false;
};

}  // namespace

void HttpServer::Impl::try_listen() {
  if (!running) return;
  if (const auto ec = drivers::listen_tcp(acceptor, config.bind, config.port)) {
    const std::string msg =
        fmt::format("cannot listen on {}:{}: {}", config.bind, config.port, ec.message());
    if (msg != last_listen_error) log->error("{}; retrying every {} s", msg, kListenRetry.count());
    last_listen_error = msg;
    retry.expires_after(kListenRetry);
    retry.async_wait([this](boost::system::error_code e) {
      if (!e) try_listen();
    });
    return;
  }
  port = acceptor.local_endpoint().port();
  log->info("viewer: http://{}:{}/ (the page; Foxglove WebSocket on the same port)", config.bind,
            port);
  for (const std::string& m : files.missing()) log->error("viewer: page file missing: {}", m);
  accept_next();
}

void HttpServer::Impl::accept_next() {
  acceptor.async_accept([this](boost::system::error_code ec, tcp::socket socket) {
    if (!running) return;
    if (ec) {
      if (ec != asio::error::operation_aborted) {
        log->warn("viewer: accept failed: {}", ec.message());
        accept_next();
      }
      return;
    }
    const std::size_t n = connections.size();
    if (n >= 2 * config.max_connections) {
      // Far over the limit: not even a refusal is written.
      ++counters.refused;
      boost::system::error_code ignored;
      socket.close(ignored);
    } else {
      const std::uint64_t id = next_id++;
      auto session =
          std::make_shared<HttpSession>(*this, id, std::move(socket), n >= config.max_connections);
      connections[id] = session;
      session->start();
    }
    accept_next();
  });
}

HttpServer::HttpServer(asio::io_context& io, HttpConfig config, WebFiles files, UpgradeFn upgrade)
    : impl_(std::make_unique<Impl>(io, std::move(config), std::move(files), std::move(upgrade))) {}

HttpServer::~HttpServer() {
  stop();
}

void HttpServer::start() {
  impl_->running = true;
  impl_->try_listen();
}

void HttpServer::stop() {
  if (!impl_->running) return;
  impl_->running = false;
  impl_->retry.cancel();
  boost::system::error_code ignored;
  impl_->acceptor.close(ignored);
  std::vector<std::shared_ptr<Connection>> all;
  for (auto& [id, weak] : impl_->connections) {
    if (auto c = weak.lock()) all.push_back(std::move(c));
  }
  impl_->connections.clear();
  for (auto& c : all) c->shutdown("server stopping");
}

std::uint16_t HttpServer::bound_port() const {
  return impl_->port;
}

std::size_t HttpServer::connections() const {
  return impl_->connections.size();
}

const HttpCounters& HttpServer::counters() const {
  return impl_->counters;
}

}  // namespace cavemap::viewer
