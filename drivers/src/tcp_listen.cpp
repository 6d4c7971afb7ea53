#include "cavemap/drivers/tcp_listen.hpp"

#include <cstdint>

namespace cavemap::drivers {

boost::system::error_code listen_tcp(boost::asio::ip::tcp::acceptor& acceptor,
                                     const std::string& bind, unsigned port) {
  boost::system::error_code ec;
  const boost::asio::ip::tcp::endpoint ep(boost::asio::ip::make_address(bind, ec),
                                          static_cast<std::uint16_t>(port));
  if (!ec) acceptor.open(ep.protocol(), ec);
  if (!ec) acceptor.set_option(boost::asio::socket_base::reuse_address(true), ec);
  if (!ec) acceptor.bind(ep, ec);
  if (!ec) acceptor.listen(boost::asio::socket_base::max_listen_connections, ec);
  if (ec) {
    boost::system::error_code ignored;
    acceptor.close(ignored);
  }
  return ec;
}

}  // namespace cavemap::drivers
