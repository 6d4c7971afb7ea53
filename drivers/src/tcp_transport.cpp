#include "cavemap/drivers/tcp_transport.hpp"

#include <fmt/format.h>
#include <boost/asio/connect.hpp>

namespace cavemap::drivers {

TcpTransport::TcpTransport(boost::asio::io_context& io, TcpSettings settings)
    : StreamTransport(boost::asio::ip::tcp::socket(io), settings.max_queued_bytes, false),
      resolver_(io),
      settings_(std::move(settings)) {}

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
            self->stream_, results,
            [self](boost::system::error_code ec2, const boost::asio::ip::tcp::endpoint&) {
              if (self->closed_) return;
              if (ec2) {
                self->fail(to_std_error(ec2), "connect");
                return;
              }
              boost::system::error_code ignored;
              self->stream_.set_option(boost::asio::ip::tcp::no_delay(true), ignored);
              if (self->callbacks_.on_open) self->callbacks_.on_open();
              if (self->closed_) return;
              self->read_more();
              // on_open may have sent already (gpsd's ?WATCH): one write in flight, never two.
              self->link_up();
            });
      });
}

void TcpTransport::close_stream() {
  resolver_.cancel();
  boost::system::error_code ignored;
  stream_.shutdown(boost::asio::ip::tcp::socket::shutdown_both, ignored);
  stream_.close(ignored);
}

std::string TcpTransport::describe() const {
  return fmt::format("tcp:{}:{}", settings_.host, settings_.port);
}

}  // namespace cavemap::drivers
