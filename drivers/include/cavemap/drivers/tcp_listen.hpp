#pragma once
// Opening a server's listening socket: the API, the NMEA output and the viewer listen the same
// way (address reuse on, so a restarted daemon gets its port back at once; the system's backlog).

#include <string>

#include <boost/asio/ip/tcp.hpp>
#include <boost/system/error_code.hpp>

namespace cavemap::drivers {

// Opens `acceptor` listening on bind:port. On failure the acceptor is closed again and the error
// says why (a bad address, the port in use, no permission).
[[nodiscard]] boost::system::error_code listen_tcp(boost::asio::ip::tcp::acceptor& acceptor,
                                                   const std::string& bind, unsigned port);

}  // namespace cavemap::drivers
