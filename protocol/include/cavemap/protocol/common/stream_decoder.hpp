#pragma once
// A framer and a decoder joined, with the counters every consumer reports: the shape shared by
// the device sessions, `cavemap decode`, the log reader and the fuzzers.

#include <cstdint>
#include <memory>

#include "cavemap/protocol/common/decoder.hpp"
#include "cavemap/protocol/common/framer.hpp"

namespace cavemap::protocol {

struct StreamStats {
  FramerStats framer;
  std::uint64_t records = 0;
  std::uint64_t decode_errors = 0;  // frames that framed but did not decode
};

// Receives what a stream yields. on_frame runs before the frame is decoded.
class StreamSink : public RecordSink {
 public:
  virtual void on_frame(const Frame&) {}
  virtual void on_decode_error(const Frame&, const DecodeError&) {}

 protected:
  ~StreamSink() = default;
};

class StreamDecoder final : private FrameSink {
 public:
  StreamDecoder(std::unique_ptr<Framer> framer, std::unique_ptr<FrameDecoder> decoder);

  void feed(Bytes chunk, RxTime time, StreamSink& sink);
  void finish() { framer_->finish(); }
  void reset() { framer_->reset(); }
  [[nodiscard]] StreamStats stats() const;

 private:
  void on_frame(const Frame& frame) override;

  class CountingSink;
  std::unique_ptr<Framer> framer_;
  std::unique_ptr<FrameDecoder> decoder_;
  StreamSink* sink_ = nullptr;  // set only during feed()
  std::uint64_t records_ = 0;
  std::uint64_t decode_errors_ = 0;
};

}  // namespace cavemap::protocol
