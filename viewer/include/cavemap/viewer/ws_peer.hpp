#pragma once
// One WebSocket connection as a protocol sees it, without Beast: the page's protocol and the
// Foxglove server are written against this, and the Beast session (http_server.cpp) implements
// it. Everything here runs on the event-loop thread.

#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>
#include <string_view>

namespace cavemap::viewer {

class WsPeer {
 public:
  virtual ~WsPeer() = default;
  [[nodiscard]] virtual std::uint64_t id() const = 0;
  [[nodiscard]] virtual const std::string& remote() const = 0;
  // Queue one message. A peer whose queue would pass its bound is dropped (and false returned):
  // a browser that stops reading never makes the daemon hold more for it.
  virtual bool send_text(std::string text) = 0;
  virtual bool send_binary(std::shared_ptr<const std::string> bytes) = 0;
  [[nodiscard]] virtual std::size_t queued_bytes() const = 0;
  [[nodiscard]] virtual bool is_open() const = 0;
  // At once: no closing handshake is waited for.
  virtual void close(std::string_view why) = 0;
  // Once everything queued so far is written (an error reply, then goodbye).
  virtual void close_when_flushed(std::string_view why) = 0;
};

class WsHandler {
 public:
  virtual ~WsHandler() = default;
  virtual void on_open() = 0;
  virtual void on_text(std::string_view message) = 0;
  virtual void on_binary(std::string_view message) = 0;
  // The queue became empty: a producer that sends one large frame at a time sends the next.
  virtual void on_drained() {}
  virtual void on_close() {}
};

}  // namespace cavemap::viewer
