#pragma once
// A TCP client link: gpsd's JSON socket, or a serial-over-IP bridge.

#include <memory>
#include <string>

#include <boost/asio/io_context.hpp>
#include <boost/asio/ip/tcp.hpp>

#include "cavemap/drivers/stream_transport.hpp"

namespace cavemap::drivers {

struct TcpSettings {
  std::string host = "127.0.0.1";
  unsigned port = 0;
  std::size_t max_queued_bytes = 64 * 1024;
};

class TcpTransport final : public StreamTransport<TcpTransport, boost::asio::ip::tcp::socket> {
 public:
  TcpTransport(boost::asio::io_context& io, TcpSettings settings);

  void start(TransportCallbacks callbacks) override;  // resolves and connects asynchronously
  [[nodiscard]] std::string describe() const override;

 private:
  void close_stream() override;

  boost::asio::ip::tcp::resolver resolver_;
  TcpSettings settings_;
};

}  // namespace cavemap::drivers
