#pragma once
// What the serial and TCP transports share once their stream is open: the read loop, the bounded
// write queue with one write in flight, the counters, and failing once. A transport derives from
// it with itself and its Asio stream, opens the stream its own way and says how it is closed.

#include <array>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>
#include <system_error>
#include <utility>

#include <boost/asio/buffer.hpp>
#include <boost/asio/write.hpp>

#include "cavemap/drivers/clock.hpp"
#include "cavemap/drivers/transport.hpp"
#include "cavemap/protocol/common/write_queue.hpp"

namespace cavemap::drivers {

template <class Derived, class Stream>
class StreamTransport : public Transport, public std::enable_shared_from_this<Derived> {
 public:
  bool send(protocol::ByteVector bytes) override {
    if (closed_) return false;
    const std::size_t n = bytes.size();
    if (!queue_.push(std::move(bytes), n)) {
      ++stats_.writes_dropped;
      stats_.bytes_dropped += n;
      return false;
    }
    if (writable_) write_next();
    return true;
  }

  // Idempotent: no callback runs again, the stream is closed, what waited to be written is gone.
  void close() override {
    if (closed_) return;
    closed_ = true;
    callbacks_ = {};
    close_stream();
    queue_.clear();
  }

  [[nodiscard]] TransportStats stats() const override {
    TransportStats s = stats_;
    s.queued_bytes = queue_.bytes();
    return s;
  }

 protected:
  // `writable`: whether queued bytes may be written before the link is up (a serial port: yes;
  // a TCP socket: only once connected, see link_up()).
  StreamTransport(Stream stream, std::size_t max_queued_bytes, bool writable)
      : stream_(std::move(stream)), queue_(max_queued_bytes), writable_(writable) {}

  // The link is writable now: what send() queued before goes out.
  void link_up() {
    writable_ = true;
    write_next();
  }

  // Cancels what is under way on the stream and closes it (once, from close()).
  virtual void close_stream() = 0;

  void read_more() {
    stream_.async_read_some(
        boost::asio::buffer(read_buffer_),
        [self = this->shared_from_this()](boost::system::error_code ec, std::size_t n) {
          if (self->closed_) return;
          if (ec) {
            self->fail(to_std_error(ec), "read");
            return;
          }
          // Both clocks, read here: the nearest point to the bytes' arrival.
          const protocol::RxTime t = now();
          if (n == 0) {
            // A tty read of 0 bytes is end of file (hung up); a socket says so as an error.
            self->fail(make_error_code(LinkErrc::end_of_file), "read");
            return;
          }
          self->callbacks_.on_bytes(protocol::Bytes(self->read_buffer_.data(), n), t);
          if (!self->closed_) self->read_more();
        });
  }

  void write_next() {
    if (closed_) return;
    const protocol::ByteVector* bytes = queue_.start_write();
    if (bytes == nullptr) return;
    boost::asio::async_write(
        stream_, boost::asio::buffer(*bytes),
        [self = this->shared_from_this()](boost::system::error_code ec, std::size_t n) {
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

  // Closes the transport, then tells the owner why (on_error runs once, after close()).
  void fail(std::error_code ec, const std::string& what) {
    auto on_error = std::move(callbacks_.on_error);
    close();
    if (on_error) on_error(ec, what);
  }

  Stream stream_;
  TransportCallbacks callbacks_;
  bool closed_ = false;

 private:
  protocol::WriteQueue<protocol::ByteVector> queue_;
  bool writable_;
  TransportStats stats_;  // queued_bytes is the queue's, filled in by stats()
  std::array<std::uint8_t, 4096> read_buffer_{};
};

}  // namespace cavemap::drivers
