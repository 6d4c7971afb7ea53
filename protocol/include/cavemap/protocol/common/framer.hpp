#pragma once
// Framing: split a byte stream into candidate frames, with no knowledge of what they mean.
//
// A framer is a pure state machine (gpsd's packet sniffer, mavlink-router's read_msg): it takes
// chunks of any size, split anywhere, resynchronises on garbage, never buffers more than its
// bound, and counts what it threw away. Decoding is a separate step (decoder.hpp), so that the
// daemon, `cavemap decode`, the simulators and the fuzzers share one framer per wire format.

#include <cstdint>

#include "cavemap/protocol/common/bytes.hpp"
#include "cavemap/protocol/common/rx_time.hpp"

namespace cavemap::protocol {

struct Frame {
  Bytes bytes;  // the whole frame as it was on the wire; valid only during the callback
  RxTime time;  // receive time of the chunk that held the frame's first byte
};

struct FramerStats {
  std::uint64_t frames = 0;         // frames delivered
  std::uint64_t bad_frames = 0;     // candidates rejected (checksum, length, terminator)
  std::uint64_t skipped_bytes = 0;  // bytes that ended up in no delivered frame
  std::uint64_t overruns = 0;       // candidates longer than the framer's bound
};

class FrameSink {
 public:
  virtual void on_frame(const Frame& frame) = 0;

 protected:
  ~FrameSink() = default;
};

class Framer {
 public:
  virtual ~Framer() = default;
  // Consumes the whole chunk; delivers 0..n frames to `sink` before returning.
  virtual void feed(Bytes chunk, RxTime time, FrameSink& sink) = 0;
  // End of stream: whatever is still buffered can never complete, so it counts as skipped.
  virtual void finish() = 0;
  // Forget buffered bytes (e.g. after the port was reopened); statistics are kept.
  virtual void reset() = 0;
  [[nodiscard]] virtual const FramerStats& stats() const = 0;
};

}  // namespace cavemap::protocol
