#pragma once
// Where raw bytes go before anything parses them: the acquisition log.
//
// A DeviceSession calls on_raw for every chunk it reads (and every chunk it writes) *before*
// framing, so a decoder bug can never lose data and a log replays byte-exactly.

#include <string_view>
#include <vector>

#include "cavemap/protocol/common/bytes.hpp"
#include "cavemap/protocol/common/rx_time.hpp"

namespace cavemap::drivers {

enum class Direction : std::uint8_t {
  rx,  // device -> host
  tx,  // host -> device (commands we sent)
};

class RawSink {
 public:
  virtual ~RawSink() = default;
  virtual void on_raw(std::string_view device, Direction direction, protocol::RxTime time,
                      protocol::Bytes bytes) = 0;
};

class NullRawSink final : public RawSink {
 public:
  void on_raw(std::string_view, Direction, protocol::RxTime, protocol::Bytes) override {}
};

// Hands every chunk to several sinks, in order.
class FanoutRawSink final : public RawSink {
 public:
  void add(RawSink& sink) { sinks_.push_back(&sink); }
  void on_raw(std::string_view device, Direction direction, protocol::RxTime time,
              protocol::Bytes bytes) override {
    for (RawSink* s : sinks_) s->on_raw(device, direction, time, bytes);
  }

 private:
  std::vector<RawSink*> sinks_;
};

}  // namespace cavemap::drivers
