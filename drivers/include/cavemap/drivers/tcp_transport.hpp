#pragma once
// A TCP client link: gpsd's JSON socket, or a serial-over-IP bridge.

#include <array>
#include <memory>
#include <string>

#include <boost/asio/io_context.hpp>
#include <boost/asio/ip/tcp.hpp>

#include "cavemap/drivers/transport.hpp"
#include "cavemap/protocol/common/write_queue.hpp"

namespace cavemap::drivers {

struct TcpSettings {
  std::string host = "127.0.0.1";
  unsigned port = 0;
  std::size_t max_queued_bytes = 64 * 1024;
};

class TcpTransport final : public Transport, public std::enable_shared_from_this<TcpTransport> {
 public:
  TcpTransport(boost::asio::io_context& io, TcpSettings settings);

  void start(TransportCallbacks callbacks) override;  // resolves and connects asynchronously
  bool send(protocol::ByteVector bytes) override;
  void close() override;
  [[nodiscard]] std::string describe() const override;
  [[nodiscard]] TransportStats stats() const override;

 private:
  void read_more();
  void write_next();
  void fail(std::error_code ec, const std::string& what);

  boost::asio::ip::tcp::resolver resolver_;
  boost::asio::ip::tcp::socket socket_;
  TcpSettings settings_;
  TransportCallbacks callbacks_;
  protocol::WriteQueue<protocol::ByteVector> queue_;
  bool connected_ = false;
  bool closed_ = false;
  TransportStats stats_;  // queued_bytes is the queue's, filled in by stats()
  std::array<std::uint8_t, 4096> read_buffer_{};
};

}  // namespace cavemap::drivers
