#include "cavemap/drivers/tcp_transport.hpp"

#include <fmt/format.h>
#include <boost/asio/connect.hpp>
#include <boost/asio/write.hpp>

#include "cavemap/drivers/clock.hpp"

namespace cavemap::drivers {

TcpTransport::TcpTransport(boost::asio::io_context& io, TcpSettings settings)
    : resolver_(io),
      socket_(io),
      settings_(std::move(settings)),
      queue_(settings_.max_queued_bytes) {}

void TcpTransport::start(TransportCallbacks callbacks) {
  callbacks_ = std::move(callbacks);
  resolver_.async_resolve(
      settings_.host, std::to_string(settings_.port),
      [self = shared_from_this()](boost::system::error_code ec,
                                  const boost::asio::ip::tcp::resolver::results_type& results) {
        if (self->closed_) return;
        if (ec) {
          self->fail(to_std_error(ec), "resolve");
          return;
        }
        boost::asio::async_connect(
            self->socket_, results,
            [self](boost::system::error_code ec2, const boost::asio::ip::tcp::endpoint&) {
              if (self->closed_) return;
              if (ec2) {
                self->fail(to_std_error(ec2), "connect");
                return;
              }
              self->connected_ = true;
              boost::system::error_code ignored;
              self->socket_.set_option(boost::asio::ip::tcp::no_delay(true), ignored);
              if (self->callbacks_.on_open) self->callbacks_.on_open();
              if (self->closed_) return;
              self->read_more();
              // on_open may have sent already (gpsd's ?WATCH): one write in flight, never two.
              self->write_next();
            });
      });
}

void TcpTransport::read_more() {
  socket_.async_read_some(boost::asio::buffer(read_buffer_),
                          [self = shared_from_this()](boost::system::error_code ec, std::size_t n) {
                            if (self->closed_) return;
                            if (ec) {
                              self->fail(to_std_error(ec), "read");
                              return;
                            }
                            const protocol::RxTime t = now();
                            self->callbacks_.on_bytes(protocol::Bytes(self->read_buffer_.data(), n),
                                                      t);
                            if (!self->closed_) self->read_more();
                          });
}

bool TcpTransport::send(protocol::ByteVector bytes) {
  if (closed_) return false;
  const std::size_t n = bytes.size();
  if (!queue_.push(std::move(bytes), n)) {
    ++stats_.writes_dropped;
    stats_.bytes_dropped += n;
    return false;
  }
  if (connected_) write_next();
  return true;
}

void TcpTransport::write_next() {
  if (closed_) return;
  const protocol::ByteVector* bytes = queue_.start_write();
  if (bytes == nullptr) return;
  boost::asio::async_write(
      socket_, boost::asio::buffer(*bytes),
      [self = shared_from_this()](boost::system::error_code ec, std::size_t n) {
        if (self->closed_) return;
        if (ec) {
          self->fail(to_std_error(ec), "write");
          return;
        }
        self->stats_.bytes_out += n;
        self->queue_.written();
        self->write_next();
      });
}

void TcpTransport::fail(std::error_code ec, const std::string& what) {
  auto on_error = std::move(callbacks_.on_error);
  close();
  if (on_error) on_error(ec, what);
}

void TcpTransport::close() {
  if (closed_) return;
  closed_ = true;
  callbacks_ = {};
  resolver_.cancel();
  boost::system::error_code ignored;
  socket_.shutdown(boost::asio::ip::tcp::socket::shutdown_both, ignored);
  socket_.close(ignored);
  queue_.clear();
}

TransportStats TcpTransport::stats() const {
  TransportStats s = stats_;
  s.queued_bytes = queue_.bytes();
  return s;
}

std::string TcpTransport::describe() const {
  return fmt::format("tcp:{}:{}", settings_.host, settings_.port);
}

}  // namespace cavemap::drivers
